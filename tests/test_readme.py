"""The README's reuse snippet runs as written, and its set-up commands match .ci/run."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _snippet(name: str) -> str:
    text = (ROOT / "README.md").read_text()
    m = re.search(rf"<!-- snippet: {name} -->\s*```python\n(.*?)```", text, re.S)
    assert m, f"README has no snippet '{name}'"
    return m.group(1)


def test_reuse_snippet_runs() -> None:
    exec(compile(_snippet("reuse"), "README.md:reuse", "exec"), {})


def test_ci_installs_and_tests_like_the_readme() -> None:
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    install = 'pip install torch==2.13.0 -e ".[dev]"'
    assert install in readme and install in ci
    # the README's test command, as CI runs it (its own line in both)
    test = "python -m pytest -n auto"
    assert f"\n{test}\n" in readme and f"\n{test}\n" in ci
    # the image is the runtime: the same torch, CPU wheels, no dev extra, the main job
    docker = (ROOT / "Dockerfile").read_text()
    assert "ARG TORCH_VERSION=2.13.0" in docker
    assert "ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu" in docker
    assert '"torch==$TORCH_VERSION" --index-url "$TORCH_INDEX_URL"' in docker
    assert "[dev]" not in docker and "pip install --no-deps /dist/*.whl" in docker
    assert '"python", "-m", "torchdoor.learn"' in docker
    assert "USER torchdoor" in docker and "VOLUME" in docker


def test_readme_is_short_and_its_links_resolve() -> None:
    """A newcomer's five minutes: at most 250 lines, and every local link and image exists."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    links = re.findall(r"\]\(([^)#\s]+)\)", text)
    assert links, "no links found: the pattern is wrong"
    for link in links:
        if "://" not in link:
            assert (ROOT / link).exists(), f"README links to {link}, which does not exist"
