"""``benchmarks/protocol.py --diagnose``: the stages of a slow experiment, read from a record."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from protocol import diagnose, fault_kinds, slow_experiments, summary_row, table


def _record() -> dict:
    """Three experiments x 6 roll-outs (rows: roll-outs 1..6; columns: experiments 0..2).

    e0 learned at 2 (fast); e1 first exploring success at 2, greedy fails after roll-outs 2
    (ending at 0.43 of 0.45: close) and 3 (0.10: short), learned at 4; e2 never opened.
    """
    return {
        "seed": 7,
        "rollouts_to_learn": [2, 4, None],
        "kinds": ["learned", "learned", "never opened"],
        "explore_success": [[0, 0, 0], [1, 1, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0], [1, 1, 0]],
        "explore_time_to_open": [
            [6.0, 6.0, 6.0],
            [3.0, 5.4, 6.0],
            [2.0, 6.0, 6.0],
            [2.0, 4.0, 6.0],
            [2.0, 3.0, 6.0],
            [2.0, 3.0, 6.0],
        ],
        "greedy_success": [[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0], [1, 1, 0]],
        "greedy_opening": [
            [0.0, 0.0, 0.0],
            [0.46, 0.43, 0.0],
            [0.46, 0.10, 0.0],
            [0.46, 0.46, 0.0],
            [0.46, 0.46, 0.0],
            [0.46, 0.46, 0.0],
        ],
    }


def test_a_slow_experiment_splits_into_search_and_carry() -> None:
    slow = slow_experiments(_record(), target=0.45, slow=2, close=0.1)
    assert [s.experiment for s in slow] == [1, 2]  # e0 learned at 2: not slow
    e1, e2 = slow
    assert (e1.first_success, e1.search, e1.carry, e1.learned_at) == (2, 2, 2, 4)
    assert (e1.greedy_fail, e1.greedy_close) == (2, 1)  # 0.43 >= 0.405; 0.10 is not
    assert e1.first_open_time == 5.4
    assert (e2.first_success, e2.search, e2.carry, e2.greedy_fail) == (None, 6, 0, 0)
    assert e2.first_open_time is None


def test_the_threshold_and_the_summary_row() -> None:
    assert slow_experiments(_record(), target=0.45, slow=4, close=0.1)[0].experiment == 2
    row = summary_row("cabinet_door", slow_experiments(_record(), 0.45, 2, 0.1), 3)
    assert row == "| cabinet_door | 2/3 | 4.0 | 1.0 | 1/2 | 5.4 s |"
    assert summary_row("door", [], 3) == "| door | 0/3 | | | | |"


def test_the_diagnosis_names_every_slow_experiment() -> None:
    record = {**_record(), "task": "cabinet_door"}
    text = diagnose([record], slow=2)
    assert "| cabinet_door | 2/3 |" in text
    assert (
        "cabinet_door s7 e1: learned at 4" in text and "cabinet_door s7 e2: learned at None" in text
    )


def test_exploration_faults_are_counted_by_kind_and_shown_in_the_table() -> None:
    import torch

    from torchdoor.interface import FAULT_GRASP, FAULT_JOINT_LIMIT, FAULT_NAMES

    class Cycle:  # what fault_kinds reads of a learner's cycle record: (E,) fault codes
        def __init__(self, codes: list[int]) -> None:
            self.fault = torch.tensor(codes)

    history = [Cycle([0, FAULT_JOINT_LIMIT, 0]), Cycle([FAULT_JOINT_LIMIT, FAULT_GRASP, 0])]
    kinds = fault_kinds(history)
    assert kinds == {FAULT_NAMES[FAULT_JOINT_LIMIT]: 2, FAULT_NAMES[FAULT_GRASP]: 1}
    record = {**_record(), "task": "t", "wall_time_s": 1.0, "explore_faults": 3,
              "explore_fault_kinds": kinds}  # fmt: skip
    row = table([record], R=6).splitlines()[-1]
    assert "| 3 (1 grasp slipped, 2 joint limit reached) |" in row
    # a record written before the kinds were kept still tabulates
    del record["explore_fault_kinds"]
    assert "| 3 | 1 s |" in table([record], R=6).splitlines()[-1]
