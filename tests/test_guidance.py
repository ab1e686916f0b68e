"""Guidance (mitlnav.plan.guidance): trap prediction, via-point legs, their deadlines and runs."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from crowded import crowded_world
from hypothesis import example, given, settings
from hypothesis import strategies as st

from mitlnav import api
from mitlnav.io import export
from mitlnav.plan.guidance import GuidanceError, refine, trap, travel_distance
from mitlnav.plan.route import segment_clearance
from mitlnav.trajectory import parse_mode_label
from mitlnav.world.inflate import aim_radius
from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import Ball

ROOT = Path(__file__).resolve().parent.parent
PAPER = api.load_world(ROOT / "specs" / "paper.yaml")
#: A start behind B ∪ O1 ∪ O2, where the paper's field stalls at the B–O2 junction [4.887, 4.662].
BEHIND = (4.5, 5.4)


def _at(start: tuple[float, ...]) -> api.World:  # type: ignore[name-defined]
    return dataclasses.replace(PAPER, start=start)


def test_section_v_is_not_guided_and_reproduces():
    p = api.plan(api.spec_of_world(PAPER), PAPER)
    assert p.guidance == () and p.example is None
    plain = api.plan(api.spec_of_world(PAPER), PAPER, guide=False).automaton
    # the same automaton, but that its reach modes are routed when they are flown (flow.guide)
    unrouted = tuple(
        dataclasses.replace(m, flow=dataclasses.replace(m.flow, guide=None)) for m in p.automaton.modes()
    )
    assert unrouted == plain.mode_table
    assert p.automaton.mode("reach:A").flow.guide == pytest.approx(0.405)
    r = api.run(p, PAPER)
    assert r.legs == ()
    assert r.events["tau1"] == pytest.approx(3.9817, abs=5e-5)
    assert r.events["tau2"] == pytest.approx(9.7488, abs=5e-5)  # B entered margin = 0.001 deep


def _paper_sets() -> tuple[list[Ball], tuple[str, ...]]:
    names = ("B", *PAPER.obstacles)
    return [PAPER.ball(n) for n in names], names


def test_the_predictor_sees_the_paper_trap_and_not_the_paper_start():
    balls, names = _paper_sets()
    a = PAPER.ball("A")
    assert trap(PAPER.start, a.center, 0.999, balls, names, 0.405) is None
    why = trap(BEHIND, a.center, 0.999, balls, names, 0.405)
    assert why is not None and "B" in why and "O2" in why


def test_without_guidance_the_paper_field_stalls_behind_b():
    w = _at(BEHIND)
    p = api.plan(api.spec_of_world(w), w, guide=False)
    r = api.run(p, w)
    assert r.outcome == "stalled"
    assert "nearest sets: B" in r.reason  # the watchdog names the sets where it stopped


def test_a_guided_reach_splits_into_legs_with_shares_of_the_deadline():
    w = _at(BEHIND)
    p = api.plan(api.spec_of_world(w), w)
    (a,) = p.guidance
    h = p.example  # the legs flown from the world's start, as compile --world shows them
    assert h is not None
    legs = [m for m in h.modes() if m.kind == "leg"]
    assert [m.name for m in legs] == [f"reach:A@{k}" for k in range(1, len(legs) + 1)]
    assert h.initial == "reach:A@1"
    # deadlines grow with the route and end before the region's own (t_u − t_a = 7)
    deadlines = [m.flow.leg_deadline({}) for m in legs]
    assert deadlines == sorted(deadlines) and 0 < deadlines[0] and deadlines[-1] < 7
    # in proportion to length: share_k = (length up to via k) / (length to A's guard sphere)
    pts = np.asarray(a.route.points)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    seg[-1] -= aim_radius(PAPER, "A")
    assert deadlines == pytest.approx(list(7.0 * np.cumsum(seg)[:-1] / seg.sum()))
    # each leg arrives in the next, the last in reach:A; the text, DOT and JSON show them
    assert h.delta("reach:A@1", "arrive") == "reach:A@2"
    assert h.delta(legs[-1].name, "arrive") == "reach:A"
    text = export.to_text(h)
    assert f"by {deadlines[0]:.4g}" in text and "reach:A@1" in text
    assert "reach:A@1" in export.to_dot(h)
    assert export.from_json(export.to_json(h)) == h
    assert parse_mode_label("reach:A@3") is not None and parse_mode_label("reach:A@3").leg == 3  # type: ignore[union-attr]


def test_a_guided_run_is_satisfied_and_never_meets_a_shell():
    w = _at(BEHIND)
    p = api.plan(api.spec_of_world(w), w)
    (a,) = p.guidance
    r = api.run(p, w)
    assert r.outcome == "done"
    assert api.check(p.spec, r.trajectory, w).satisfied
    # after the first leg (the start is only 0.05 from B) and on the last straight run into A,
    # u_β's shells (width δ_leg) are never entered: the field is u_γ alone
    avoided = p.automaton.mode("reach:A").flow.avoid
    on_legs = np.array([m.startswith("reach:A") and m != "reach:A@1" for m in r.trajectory.mode])
    xs = r.trajectory.x[on_legs]
    c = np.array([w.ball(n).center for n in avoided])
    rad = np.array([w.ball(n).radius for n in avoided])
    cl = np.min(np.linalg.norm(xs[:, None, :] - c, axis=-1) - rad, axis=1)
    assert float(np.min(cl)) > a.delta


def test_route_segments_keep_half_the_clearance():
    w = _at((7.9, 12.0))
    (a,) = api.plan(api.spec_of_world(w), w).guidance
    pts = np.asarray(a.route.points)
    balls, _ = _paper_sets()
    c = np.array([b.center for b in balls])
    rad = np.array([b.radius for b in balls])
    cl = segment_clearance(pts[1:-2], pts[2:-1], c, rad)
    assert np.all(cl >= 0.5 * a.clearance - 1e-9)


def _enclosed_world() -> api.World:  # type: ignore[name-defined]
    # sixteen obstacles on a circle, 0.04 apart: disjoint (Assumption 2), but a body of radius 0.1
    # passes none of the gaps
    angles = np.linspace(0, 2 * math.pi, 17)[:-1] + math.pi / 16
    ring = [{"center": [6 * math.cos(t), 6 * math.sin(t)], "radius": 1.15} for t in angles]
    return world_from_mapping(
        {
            "formula": "F[0, 10] G[0, 1] A",
            "workspace": {"radius": 12},
            "start": [9.0, 0.5],
            "regions": {"A": {"center": [0, 0], "radius": 1, "task": "hold"}},
            "obstacles": ring,
            "robot": {"radius": 0.1},
        },
        path="<enclosed>",
    )


def test_a_trapped_mode_without_a_route_is_refused():
    w = _enclosed_world()
    with pytest.raises(GuidanceError, match="no collision-free route"):
        api.plan(api.spec_of_world(w), w)


def test_guidance_leaves_an_automaton_without_traps_unchanged():
    w = _at((-12.0, -2.0))
    p = api.plan(api.spec_of_world(w), w, guide=False)
    h, approaches = refine(p.automaton, w)
    assert approaches == () and h is p.automaton


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.sampled_from([2, 2, 3]))
@example(seed=7, n=2)  # the slowest seed below 10: 107 000 right-hand-side evaluations
def test_crowded_worlds_are_satisfied_or_refused(seed, n):
    # a fast subset of benchmarks/bench_guidance.py: every feasible crowded mission is satisfied
    try:
        w = crowded_world(seed, n)
    except RuntimeError:
        return
    # Only the work budget (simulation.max_rhs_evaluations, 300 000 by default) may end the run: the
    # wall-time safety net would end a run that is merely slow on a loaded machine (seed 7 in 2-D
    # needs 107 000 evaluations, 3.4 s of CPU, which took more than 15 s of wall time under load).
    w = dataclasses.replace(w, simulation=dataclasses.replace(w.simulation, max_wall_time=math.inf))
    try:
        p = api.plan(api.spec_of_world(w), w)
    except GuidanceError:
        return
    r = api.run(p, w)
    assert api.check(p.spec, r.trajectory, w).satisfied, r.reason


def test_travel_distance_is_the_route_around_the_avoided_sets():
    w = _at(BEHIND)
    a_ball = PAPER.ball("A")
    straight = float(np.linalg.norm(np.subtract(BEHIND, a_ball.center))) - a_ball.radius
    around = travel_distance(w, BEHIND, "A", ("B",))
    # B ∪ O1 ∪ O2 is in the way: the bound is longer than the straight line, and no longer than
    # the guided route (which keeps a wider clearance)
    (g,) = api.plan(api.spec_of_world(w), w).guidance
    assert straight + 1.0 < around <= g.route.length - a_ball.radius + 1e-9
    # nothing in the way: the straight distance
    assert travel_distance(w, (-1.5, 1.5), "A") == pytest.approx(math.hypot(1.5, 1.5) - 1.0)
