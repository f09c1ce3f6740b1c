"""A run folder is held by its process: two writers never share one, a dead holder's lock is
taken over, and a folder that holds something else is not a run folder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from torchdoor.apps.learn import main
from torchdoor.apps.run import LOCK_FILE, hold_run_folder

HOLD = (
    "import sys, time; from pathlib import Path; from torchdoor.apps.run import hold_run_folder\n"
    "with hold_run_folder(Path(sys.argv[1])):\n"
    "    print('held', flush=True); time.sleep(60)\n"
)


def test_a_folder_held_by_a_live_run_is_refused_and_a_dead_ones_lock_taken_over(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "run"
    folder.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE,
                              text=True)  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        (folder / "config.yaml").write_text("{}\n")  # a run's folder, as learn writes it
        args = ["--experiments", "1", "--rollouts", "1", "--workers", "0", "--no-progress"]
        assert main([*args, "--logdir", str(folder)]) == 2
        err = capsys.readouterr().err
        assert f"held by process {holder.pid}" in err and str(folder) in err
        with (
            pytest.raises(Exception, match=f"held by process {holder.pid}"),
            hold_run_folder(folder),
        ):
            pass
    finally:
        holder.send_signal(signal.SIGKILL)  # killed: its lock stays behind
        holder.wait()
    assert (folder / LOCK_FILE).is_file()
    with hold_run_folder(folder):
        assert (folder / LOCK_FILE).read_text().split()[0] == str(os.getpid())
    assert f"taking over the lock of process {holder.pid}" in capsys.readouterr().err
    assert not (folder / LOCK_FILE).exists()  # released at the end


def test_a_finished_run_leaves_no_lock_and_a_foreign_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run"
    args = ["--experiments", "1", "--rollouts", "1", "--workers", "0", "--no-progress"]
    assert main([*args, "--logdir", str(run)]) == 0
    assert (run / "summary.json").is_file() and not (run / LOCK_FILE).exists()
    other = tmp_path / "tasks"
    other.mkdir()
    (other / "gen0000_door.yaml").write_text("name: x\n")  # say, a generate output
    capsys.readouterr()
    assert main([*args, "--logdir", str(other)]) == 2
    assert "no torchdoor run" in capsys.readouterr().err
    assert not (other / "config.yaml").exists()  # nothing written into it
