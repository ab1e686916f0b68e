"""Geometric interpolation (mitlnav.check.atoms.refine): straight-line motion between samples.

Oracles: the exact quadratic ‖x(s) − c‖² on each segment, and dense resampling of the polyline.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from mitlnav import api
from mitlnav.check.atoms import atom_signals, refine
from mitlnav.check.monitor import satisfaction
from mitlnav.cli import main
from mitlnav.mitl.parser import parse
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import Ball, Obstacle, Region, World

DATA = Path(__file__).parent / "data"
BALL = Ball((0.0, 0.0), 1.5)
WORLD = World(50.0, (0.0, 0.0), {"R": Region("R", Ball((1.0, 2.0), 1.0), None)}, {"O1": Obstacle("O1", BALL)})


def test_a_pass_through_an_obstacle_between_samples_is_violated() -> None:
    """The issue's log: (0, [-4, 0]), (1, [3.5, 0]), (2, [3.5, 0]) crosses O1 (centre 0, radius 1.5)."""
    traj = Trajectory(np.array([0.0, 1.0, 2.0]), np.array([[-4.0, 0.0], [3.5, 0.0], [3.5, 0.0]]), ("",) * 3)
    spec = api.parse_spec("G !O1")
    v = api.check(spec, traj, WORLD)
    assert v.satisfied is False
    c = v.conjuncts[0]
    assert c.first_failure == pytest.approx(2.5 / 7.5)  # enters at x = -1.5
    assert c.robustness == pytest.approx(-1.5)  # deepest at the centre, t = 4 / 7.5
    assert any("sampling is coarse" in n for n in v.notes)
    old = api.check(spec, traj, WORLD, interpolation="robustness")
    assert old.satisfied is True and old.conjuncts[0].robustness == pytest.approx(2.0)


def test_the_cli_says_violated_for_the_pass_through_log() -> None:
    r = CliRunner().invoke(main, ["check", str(DATA / "pass_through.yaml"), str(DATA / "pass_through.csv")])
    assert r.exit_code == 1, r.output
    assert "VIOLATED" in r.stdout and "obstacle O1 entered at t = 0.33 s" in r.stdout
    assert "warning: the sampling is coarse for the geometry" in r.stderr
    args = [
        "check",
        str(DATA / "pass_through.yaml"),
        str(DATA / "pass_through.csv"),
        "--interpolation",
        "robustness",
    ]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0 and "SATISFIED" in r.stdout
    assert "can miss a pass through a set" in r.stderr


def test_a_ros_log_checks_with_one_command() -> None:
    r = CliRunner().invoke(
        main,
        [
            "check",
            "specs/fig2.yaml",
            str(DATA / "ros_pose.csv"),
            "--time",
            "%time",
            "--time-scale",
            "1e-9",
            "--position",
            "field.pose.position.x,field.pose.position.y",
        ],
    )
    assert r.exit_code == 0, r.output
    assert "SATISFIED" in r.stdout
    assert "the trace starts at t0 = 1734567890" in r.stderr and "checked from its first sample" in r.stderr


_coord = st.floats(-6, 6, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    pts=st.lists(st.tuples(_coord, _coord), min_size=2, max_size=6),
    cx=st.floats(-3, 3),
    cy=st.floats(-3, 3),
    r=st.floats(0.2, 4),
)
def test_refined_atoms_are_exact_for_straight_segments(pts, cx, cy, r) -> None:
    """Sign of ρ at dense points = the atom's satisfaction set; extrema of ρ are breakpoints."""
    x = np.array(pts, dtype=float)
    t = np.arange(len(pts), dtype=float)
    ball = Ball((cx, cy), r)
    world = World(50.0, (0.0, 0.0), {}, {"O": Obstacle("O", ball)})
    traj = Trajectory(t, x, ("",) * len(t))
    sig = atom_signals(parse("G !O"), traj, world)["O"]
    inside = satisfaction(parse("O"), {"O": sig})
    # dense oracle on each segment
    s = np.linspace(0.0, 1.0, 401)
    for k in range(len(t) - 1):
        xs = x[k] + s[:, None] * (x[k + 1] - x[k])
        dist = np.hypot(xs[:, 0] - cx, xs[:, 1] - cy)
        rho = r - dist
        ts = t[k] + s
        for tj, rj in zip(ts, rho, strict=True):
            if abs(rj) > 1e-9:
                assert inside.contains(float(tj)) == (rj > 0), (tj, rj)
        # the exact minimum distance on the segment is a value of the signal (robustness exact at extrema)
        d = x[k + 1] - x[k]
        dd = float(d @ d)
        p = x[k] - np.array([cx, cy])
        sstar = min(1.0, max(0.0, -float(p @ d) / dd)) if dd > 0 else 0.0
        best = r - float(np.hypot(*(p + sstar * d)))
        seg = (sig.t >= t[k]) & (sig.t <= t[k + 1])
        assert float(sig.v[seg].max()) == pytest.approx(best, abs=1e-9)
        assert float(rho.max()) <= best + 1e-9


def test_refine_inserts_crossings_on_the_sphere_and_keeps_labels() -> None:
    traj = Trajectory(np.array([0.0, 1.0]), np.array([[-4.0, 0.0], [4.0, 0.0]]), ("reach:R", "done"))
    ref = refine(traj, [BALL])
    assert ref.inserted == 3  # two crossings and the closest approach
    assert ref.traj.t.tolist() == pytest.approx([0.0, 2.5 / 8, 0.5, 5.5 / 8, 1.0])
    assert ref.traj.mode == ("reach:R",) * 4 + ("done",)
    assert ref.crossings[0].tolist() == pytest.approx([2.5 / 8, 5.5 / 8])
    sig = atom_signals(parse("G !O1"), traj, WORLD)["O1"]
    assert sig.v[1] == 0.0 and sig.v[3] == 0.0  # on the sphere exactly, not a rounding of it
    assert math.isclose(sig.v[2], 1.5)


def test_a_robot_at_rest_adds_nothing() -> None:
    traj = Trajectory(np.array([0.0, 1.0, 2.0]), np.zeros((3, 2)), ("",) * 3)
    assert refine(traj, [BALL]).inserted == 0


@given(
    pts=st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=12),
    labels=st.lists(st.sampled_from(["reach:R", "task:R", "done", ""]), min_size=12, max_size=12),
)
def test_refined_robustness_and_runs_are_those_of_the_refined_trajectory(
    pts: list[tuple[float, float]], labels: list[str]
) -> None:
    """The refinement stores no refined positions or labels: its robustness and its mode runs equal those
    computed on the refined trajectory itself, bit for bit."""
    from mitlnav.check.atoms import _Runs, ball_robustness

    n = len(pts)
    traj = Trajectory(np.arange(n, dtype=float), np.array(pts), tuple(labels[:n]))
    balls = [BALL, Ball((1.0, -1.0), 0.5)]
    ref = refine(traj, balls)
    whole = ref.traj
    assert whole.t is ref.t and whole.x.shape == (ref.t.shape[0], 2)
    for b in balls:
        np.testing.assert_array_equal(ref.robustness(b), ball_robustness(whole, b.center, b.radius))
    if any(traj.mode):
        runs, want = ref.runs(), _Runs(whole)
        np.testing.assert_array_equal(runs.starts, want.starts)
        np.testing.assert_array_equal(runs.lengths, want.lengths)
        assert runs.parsed == want.parsed
