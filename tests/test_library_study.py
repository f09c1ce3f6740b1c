"""``benchmarks/library_study.py --library``: the leave-one-out and unrelated libraries made from
a built library's entries."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from library_study import build_libraries

from torchdoor.tasks.schema import load_task
from torchdoor.training.library import Library


def test_the_variants_leave_out_the_task_or_its_joint_type(tmp_path: Path) -> None:
    args = argparse.Namespace(library="default", runs=None, source_robot="lwr4", take="opening",
                              rank="general", variants=["none", "loo", "unrelated"], out=tmp_path,
                              workers=1)  # fmt: skip
    full = Library.load("default")
    libraries = build_libraries(args, ["door", "drawer_knob"])
    assert set(libraries) == {(v, t) for v in ("loo", "unrelated") for t in ("door", "drawer_knob")}
    for task in ("door", "drawer_knob"):
        loo = Library.load(libraries[("loo", task)])
        assert {e.name for e in loo.entries} == {e.name for e in full.entries if e.task != task}
        kind = load_task(task).opening.type
        unrelated = Library.load(libraries[("unrelated", task)])
        assert unrelated.entries, "the other joint type has entries in the shipped library"
        assert all(load_task(e.task).opening.type != kind for e in unrelated.entries)
        # what each entry opened when the library was built travels with it (the tries' order)
        assert all(e.opens == {x.name: x for x in full.entries}[e.name].opens for e in loo.entries)


def test_a_library_without_the_source_arm_is_refused(tmp_path: Path) -> None:
    import pytest

    args = argparse.Namespace(library="default", runs=None, source_robot="iiwa",
                              take="opening", rank="general", variants=["loo"], out=tmp_path,
                              workers=1)  # fmt: skip
    with pytest.raises(SystemExit, match="no entry of iiwa"):
        build_libraries(args, ["door"])
