"""Task (Q) occurrences and atom signals (mitlnav.check.atoms)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from strategies import formulas

from mitlnav.check.atoms import TASK_SUFFIX, atom_signals, tag_task_atoms, task_occurrences
from mitlnav.check.monitor import satisfaction
from mitlnav.errors import SpecError, TrajectoryError
from mitlnav.mitl.parser import parse
from mitlnav.mitl.passes import normalize, subformulas
from mitlnav.mitl.printer import to_text
from mitlnav.mitl.syntax import Formula, Prop
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import Ball, Circle, Converge, Obstacle, Region, World

WORLD = World(
    15.0,
    (-4.0, 11.0),
    {
        "A": Region("A", Ball((0.0, 0.0), 1.0), Circle()),
        "B": Region("B", Ball((3.0, 4.0), 2.0), Converge()),
        "C": Region("C", Ball((-8.0, -8.0), 1.0), None),
    },
    {"O1": Obstacle("O1", Ball((0.0, 5.0), 3.0))},
)


def q_spans(phi: Formula) -> list[tuple[int, int]]:
    tagged = tag_task_atoms(phi, WORLD)
    return sorted(
        (s.span.start, s.span.end)
        for s in subformulas(tagged)
        if isinstance(s, Prop) and s.name.endswith(TASK_SUFFIX)
    )


@pytest.mark.parametrize(
    ("text", "tasks"),
    [
        ("F[0, 25] G[0, 3] B", {"B"}),
        ("!B U[0, 10] G[0, 3] A", {"A"}),  # B under ¬: a P atom
        ("F[0, 5] A", set()),  # not under G
        ("G !A", set()),  # negative polarity
        ("!F !A", {"A"}),  # = G A after normalize
        ("G[0, 3] A -> F B", set()),  # the left side of -> is negative
        ("G (A -> B)", {"B"}),
        ("!(A U G B)", set()),  # a negated Until keeps its ¬: everything inside is under ¬
        ("G[0, 3] C", set()),  # C has no task
        ("G !O1", set()),
    ],
)
def test_task_occurrences(text: str, tasks: set[str]) -> None:
    assert task_occurrences(parse(text, "<t>"), WORLD) == frozenset(tasks)


@given(phi=formulas(("A", "B", "C"), max_depth=4, max_leaves=6))
def test_tagging_the_original_equals_tagging_the_normalized_formula(phi: Formula) -> None:
    """The Q rule is stated on normalize(φ); tagging the original (as the verdict does) picks the same
    occurrences, identified by their source spans (normalize keeps the spans of propositions)."""
    parsed = parse(to_text(phi), "<t>")
    assert q_spans(parsed) == q_spans(normalize(parsed))


def _traj(modes: list[str]) -> Trajectory:
    t = np.arange(len(modes), dtype=float)
    x = np.zeros((len(modes), 2))
    x[:, 0] = 0.5  # inside A (radius 1): region robustness 0.5 everywhere
    return Trajectory(t, x, tuple(modes))


def test_task_atom_is_active_on_the_closed_run() -> None:
    """task:A labelled at samples 2, 3, 4 (so on [2, 5)), followed by done at 5: active on [2, 5]."""
    traj = _traj(["reach:A", "reach:A", "task:A", "task:A", "task:A", "done", "done"])
    phi = tag_task_atoms(parse("G[0, 3] A", "<t>"), WORLD)
    sig = atom_signals(phi, traj, WORLD)["A" + TASK_SUFFIX]
    assert sig.at(2.0) == 0.5 and sig.at(5.0) == 0.5 and sig.at(3.5) == 0.5
    assert sig.at(1.999) == -math.inf and sig.at(5.001) == -math.inf
    sat = satisfaction(phi, {"A" + TASK_SUFFIX: sig}, domain=(0.0, 6.0))
    assert sat.contains(2.0)  # G[0,3] q holds at the task start: the run lasts exactly 3 s
    assert not sat.contains(1.0) and not sat.contains(2.5)


def test_without_mode_labels_a_task_atom_is_its_region() -> None:
    traj = _traj([""] * 5)
    phi = tag_task_atoms(parse("G[0, 3] A", "<t>"), WORLD)
    sig = atom_signals(phi, traj, WORLD)["A" + TASK_SUFFIX]
    assert np.all(sig.v == 0.5)


def test_region_and_obstacle_robustness_is_radius_minus_distance() -> None:
    traj = Trajectory(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [0.0, 9.0]]), ("", ""))
    sigs = atom_signals(parse("F B | G !O1", "<t>"), traj, WORLD, "robustness")
    assert sigs["B"].v.tolist() == pytest.approx([2 - 5.0, 2 - math.hypot(3, 5)])
    assert sigs["O1"].v.tolist() == [3 - 5.0, 3 - 4.0]
    # linear in time between samples, not the distance of the interpolated position (docs/semantics.md §1)
    assert sigs["O1"].at(0.5) == pytest.approx(-1.5)


def test_unknown_atom_names_the_atom_and_its_position() -> None:
    text = "F[0, 5] A &\n  G !Zed"
    traj = _traj(["", ""])
    with pytest.raises(SpecError) as e:
        atom_signals(parse(text, "<t>"), traj, WORLD)
    err = e.value
    assert "'Zed'" in err.reason and err.line == 2 and err.column == 6
    assert "known names: A, B, C, O1" in (err.hint or "")


def test_dimension_mismatch_is_an_error() -> None:
    traj = Trajectory(np.array([0.0, 1.0]), np.zeros((2, 3)), ("", ""))
    with pytest.raises(TrajectoryError, match="dimension 3"):
        atom_signals(parse("F A", "<t>"), traj, WORLD)


def ball_robustness_reference(traj: Trajectory, center: tuple[float, ...], radius: float) -> np.ndarray:
    """``atoms.ball_robustness`` in one row-wise formula (the reference of the planar fast path)."""
    d = traj.x - np.asarray(center, dtype=float)
    return radius - np.sqrt(np.einsum("ij,ij->i", d, d))


def test_planar_ball_robustness_equals_the_row_formula() -> None:
    """The column-wise planar fast path gives the same floats as the row-wise einsum (and 3-D uses it)."""
    from mitlnav.check.atoms import ball_robustness

    rng = np.random.default_rng(11)
    for dim in (2, 3):
        for scale in (1e-6, 1.0, 1e3):
            n = 5000
            x = rng.normal(size=(n, dim)) * scale
            traj = Trajectory(np.arange(n, dtype=float), x, ("",) * n)
            center = tuple(rng.normal(size=dim).tolist())
            got = ball_robustness(traj, center, 1.5)
            want = ball_robustness_reference(traj, center, 1.5)
            assert got.tobytes() == want.tobytes()
