"""The trajectory value: shapes, mode runs and spans."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mitlnav import api
from mitlnav.trajectory import ModeLabel, Trajectory, parse_mode_label

SPECS = Path(__file__).resolve().parents[1] / "specs"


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


@pytest.mark.parametrize("world", ["wait_leave", "paper", "stay"])
def test_every_mode_name_the_planner_builds_is_a_label_of_its_kind(world: str) -> None:
    """The simulator writes mode names into trajectories; the label convention must read every one back
    (a wait or leave mode's label was once rejected by ``check``)."""
    w = api.load_world(SPECS / f"{world}.yaml")
    for m in api.plan(api.spec_of_world(w), w).automaton.modes():
        label = parse_mode_label(m.name)
        assert label is not None, m.name
        assert label.kind == ("reach" if m.kind == "leg" else m.kind)
        assert label.region == m.region


@pytest.mark.parametrize(
    ("name", "label"),
    [
        ("leave:A#2", ModeLabel("leave", "A", 2)),
        ("wait:B", ModeLabel("wait", "B")),
        ("reach:A#2@3", ModeLabel("reach", "A", 2, 3)),
        ("violated", ModeLabel("violated")),
    ],
)
def test_labels_parse(name: str, label: ModeLabel) -> None:
    assert parse_mode_label(name) == label


@pytest.mark.parametrize("name", ["wait", "wait:", "task:A@1", "leave:A#1", "leg:A", "done:A", "reach:1A"])
def test_non_labels_are_rejected(name: str) -> None:
    assert parse_mode_label(name) is None
