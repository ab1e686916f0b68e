"""The trajectory value: shapes, mode runs and spans."""

from __future__ import annotations

import numpy as np
import pytest

from mitlnav.trajectory import Trajectory


def _traj(labels: tuple[str, ...]) -> Trajectory:
    n = len(labels)
    return Trajectory(np.arange(n, dtype=float) * 0.5, np.zeros((n, 2)), labels)


def test_mode_runs_join_at_the_next_runs_first_sample() -> None:
    tr = _traj(("reach:A", "reach:A", "task:A", "task:A", "task:A", "done"))
    assert tr.mode_runs() == (("reach:A", 0, 2), ("task:A", 2, 5), ("done", 5, 5))
    assert tr.mode_spans() == (("reach:A", 0.0, 1.0), ("task:A", 1.0, 2.5), ("done", 2.5, 2.5))


def test_mode_runs_of_one_label_and_of_an_unlabelled_log() -> None:
    assert _traj(("",) * 3).mode_runs() == (("", 0, 2),)
    assert _traj(("a", "b")).mode_spans() == (("a", 0.0, 0.5), ("b", 0.5, 0.5))


def test_shapes_are_checked() -> None:
    with pytest.raises(ValueError, match="shapes disagree"):
        Trajectory(np.arange(3.0), np.zeros((2, 2)), ("",) * 3)
    with pytest.raises(ValueError, match="mode labels"):
        Trajectory(np.arange(2.0), np.zeros((2, 2)), ("",))
