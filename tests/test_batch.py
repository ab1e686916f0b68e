"""The batch engine against the ``solve_ivp`` reference, and the batch fields against the single-run ones."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitlnav import api
from mitlnav.control.batch import simulate_batch
from mitlnav.control.disturbance import disturbance_rows, disturbance_signal
from mitlnav.control.fields import (
    Attract,
    CircleTask,
    ConvergeTask,
    PhaseArrays,
    Repel,
    attract_batch,
    attract_xi_batch,
    circle_batch,
    circle_plane_batch,
    converge_batch,
    phase_parameters,
    phase_parameters_batch,
    repel_pairs,
)
from mitlnav.control.robots import SingleIntegrator, Unicycle
from mitlnav.control.simulate import simulate
from mitlnav.errors import SimulationError
from mitlnav.world.model import Ball, Disturbance

SPECS = Path(__file__).resolve().parent.parent / "specs"

coord = st.floats(-14.0, 14.0, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=1, max_size=12), st.floats(0.05, 2.0), st.booleans())
def test_repel_pairs_sum_to_the_repel_field(points, delta, band):
    w = api.load_world(SPECS / "paper.yaml")
    balls = [o.ball for o in w.obstacles.values()]
    goal = np.array([3.0, 4.0])
    rep = Repel.around(goal, balls, delta, band=band)
    x = np.array(points, dtype=float)
    rows, cols = np.meshgrid(np.arange(len(x)), np.arange(len(balls)), indexing="ij")
    rows, cols = rows.ravel(), cols.ravel()
    terms = repel_pairs(
        x[rows],
        np.repeat(goal[None, :], rows.size, axis=0),
        rep.centres[cols],
        rep.radii[cols],
        rep._shell[cols],
        rep.normals[cols],
        band=band,
    )
    got = np.zeros_like(x)
    np.add.at(got, rows, terms)
    want = np.array([rep(0.0, xi) for xi in x])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=1, max_size=8), st.floats(0.5, 12.0), st.floats(0.0, 5.0))
def test_batch_attract_and_tasks_equal_the_single_run_fields(points, time_left, s):
    ball = Ball((0.0, 0.0), 1.0)
    x = np.array(points, dtype=float)
    pb = phase_parameters_batch(x, ball, np.full(len(x), time_left), k=1.0, margin=1e-3)
    for i, xi in enumerate(x):
        p = phase_parameters(xi, ball, time_left, k=1.0, margin=1e-3)
        assert (pb.rho0[i], pb.rho_inf[i], pb.l[i]) == pytest.approx((p.rho0, p.rho_inf, p.l), rel=1e-14)
        a = Attract(np.zeros(2), p, 1.0)
        one = PhaseArrays(pb.rho0[i : i + 1], pb.rho_inf[i : i + 1], pb.l[i : i + 1], 1.0)
        got = attract_batch(np.zeros(2), one, np.array([1.0]), np.array([1.0 + s]), xi[None, :])[0]
        np.testing.assert_allclose(got, a(1.0 + s, xi), rtol=1e-12, atol=1e-12)
        xi_b = attract_xi_batch(np.zeros(2), one, np.array([1.0]), np.array([1.0 + s]), xi[None, :])[0]
        assert xi_b == pytest.approx(float(a.xi(1.0 + s, xi)), rel=1e-12)
    centre = np.array([0.5, -0.5])
    d_a, u1, u2 = circle_plane_batch(centre, x)
    for i, xi in enumerate(x):
        for direction, sign in (("clockwise", 1.0), ("counterclockwise", -1.0)):
            c = CircleTask.at(centre, xi, 2.0, direction)
            y = xi + np.array([0.1, 0.2])
            got = circle_batch(
                centre,
                np.array([2.0]),
                np.array([sign]),
                d_a[i : i + 1],
                u1[i : i + 1],
                u2[i : i + 1],
                y[None, :],
            )[0]
            np.testing.assert_allclose(got, c(0.0, y), rtol=1e-12, atol=1e-12)
        conv = ConvergeTask(centre, 0.9)
        got = converge_batch(centre, np.array([0.9]), xi[None, :])[0]
        np.testing.assert_allclose(got, conv(0.0, xi), rtol=1e-12, atol=1e-12)


def _plan(path):
    w = api.load_world(path)
    p = api.plan(api.spec_of_world(w), w)
    return w, p, api.simulation_horizon(p)


def _agree(b, ref):
    assert b.outcome == ref.outcome, (b.reason, ref.reason)
    # the reference records a leave mode's eventless reset under the name "" (not a τ of the plan)
    ref_events = {k: v for k, v in ref.events.items() if k}
    assert b.events.keys() == ref_events.keys()
    for k, v in ref_events.items():
        assert abs(b.events[k] - v) < 1e-6
    assert b.min_clearance == pytest.approx(ref.min_clearance, abs=1e-6)
    assert b.nearest_obstacle == ref.nearest_obstacle
    assert b.peak_speed == pytest.approx(ref.peak_speed, rel=1e-4)
    assert b.rhs_evaluations == ref.rhs_evaluations
    assert [m.name for m in b.modes] == [m.name for m in ref.modes]
    for m, r in zip(b.modes, ref.modes, strict=True):
        assert (m.start, m.end) == pytest.approx((r.start, r.end), abs=1e-6)
        assert m.event == r.event


@pytest.mark.parametrize("guide", [True, False])
def test_paper_world_starts_agree_with_the_reference(guide):
    """The paper's start, the B/O2 trap [12, 8] and the M₄ ray [0, −12], run together; routed from
    where they start (docs/guidance.md) every one completes, and with the paper's field alone the
    trap is a stall, in both engines alike."""
    w = api.load_world(SPECS / "paper.yaml")
    p = api.plan(api.spec_of_world(w), w, guide=guide)
    T = api.simulation_horizon(p)
    starts = [w.start, (12.0, 8.0), (0.0, -12.0), (-13.0, -2.0), (9.0, -9.0)]
    runs = simulate_batch(p.automaton, w, np.array(starts), t_final=T)
    outcomes = []
    for s, b in zip(starts, runs, strict=True):
        ref = simulate(p.automaton, w, x0=s, t_final=T)
        _agree(b, ref)
        outcomes.append(b.outcome)
        assert b.start == pytest.approx(s)
        assert np.all(np.diff(b.trajectory.t) > 0)
    if guide:
        assert outcomes == ["done"] * len(starts)
        assert runs[1].legs and all(leg.name.startswith("reach:A@") for leg in runs[1].legs)
    else:
        assert "stalled" in outcomes and "done" in outcomes
        assert runs[1].cause == "stalled" and "nearest sets: B" in runs[1].reason


def _example_worlds() -> list[str]:
    return sorted(path.stem for path in SPECS.glob("*.yaml"))


@pytest.mark.parametrize("name", _example_worlds())
def test_every_example_world_has_the_same_outcome_on_the_batch_engine_and_simulate(name):
    """Every world in specs/ (sampled ones flown start by start through the executor): the batch
    engine's vector path (two rows) and simulate -- the reference in continuous time -- agree on the
    outcome, the events and the modes."""
    w = api.load_world(SPECS / f"{name}.yaml")
    p = api.plan(api.spec_of_world(w), w)
    T = api.simulation_horizon(p)
    rows = simulate_batch(p.automaton, w, np.array([w.start, w.start]), t_final=T)
    ref = api.run(p, w, engine="reference")
    for b in rows:
        _agree_loosely(b, ref)


@pytest.mark.parametrize("name", ["chain", "fig3", "patrol", "space", "stay", "window_avoid", "wait_leave"])
def test_spec_worlds_agree_with_the_reference(name):
    w, p, T = _plan(SPECS / f"{name}.yaml")
    b = simulate_batch(p.automaton, w, np.array([w.start]), t_final=T)[0]
    ref = api.run(p, w)
    _agree(b, ref)
    # the same resampling of the dense output (a chord at a rounding tie may add one sample)
    assert abs(len(b.trajectory.t) - len(ref.trajectory.t)) <= 2
    spans, ref_spans = b.trajectory.mode_spans(), ref.trajectory.mode_spans()
    assert [s[0] for s in spans] == [s[0] for s in ref_spans]
    np.testing.assert_allclose([s[1:] for s in spans], [s[1:] for s in ref_spans], atol=1e-6)


def test_a_start_is_independent_of_its_batch():
    """Lockstep must not couple starts: a run alone and among others is bit-identical."""
    w, p, T = _plan(SPECS / "paper.yaml")
    alone = simulate_batch(p.automaton, w, np.array([(-13.0, -2.0)]), t_final=T)[0]
    among = simulate_batch(p.automaton, w, np.array([w.start, (-13.0, -2.0), (0.0, -12.0)]), t_final=T)[1]
    assert alone.events == among.events
    assert np.array_equal(alone.trajectory.x, among.trajectory.x)
    assert alone.rhs_evaluations == among.rhs_evaluations


def test_guided_legs_agree_with_the_reference():
    """From the B/O2 trap [12, 8] guidance splits reach:A into legs through via-points."""
    w = api.load_world(SPECS / "paper.yaml")
    w = __import__("dataclasses").replace(w, start=(12.0, 8.0))
    p = api.plan(api.spec_of_world(w), w)
    assert p.example is not None and any(m.kind == "leg" for m in p.example.modes())
    T = api.simulation_horizon(p)
    starts = [(12.0, 8.0), (11.5, 8.5), (12.5, 6.0)]
    # the automaton flown routes each start from where it is; the example flies the world start's legs
    for h in (p.automaton, p.example):
        runs = simulate_batch(h, w, np.array(starts), t_final=T)
        for s, b in zip(starts, runs, strict=True):
            _agree(b, simulate(h, w, x0=s, t_final=T))
        assert runs[0].outcome == "done"


def _with_disturbance(w, bound, kind="random", seed=0):
    d = Disturbance(bound, kind, seed)
    return dataclasses.replace(w, simulation=dataclasses.replace(w.simulation, disturbance=d))


def _agree_loosely(b, ref):
    """The engine's contract against the reference off the float-exact path (robots.py's law and the
    disturbance in numpy): the same outcome and modes, τᵢ within 1e-3 s, clearance within 1e-4."""
    assert b.outcome == ref.outcome, (b.reason, ref.reason)
    ref_events = {k: v for k, v in ref.events.items() if k}
    assert b.events.keys() == ref_events.keys()
    for k, v in ref_events.items():
        assert abs(b.events[k] - v) < 1e-3
    assert abs(b.min_clearance - ref.min_clearance) < 1e-4
    assert b.nearest_obstacle == ref.nearest_obstacle
    assert [m.name for m in b.modes] == [m.name for m in ref.modes]


_STARTS = [None, (0.0, -12.0), (-13.0, -2.0), (9.0, -9.0)]


@pytest.mark.parametrize(
    ("name", "disturbance"),
    [
        ("paper_robot", None),
        ("paper_unicycle", None),
        ("paper_robot", ("random", 0.2)),
        ("paper", ("constant", 0.3)),
        ("paper_unicycle", ("random", 0.1)),
    ],
)
def test_speed_limited_unicycle_and_disturbed_worlds_agree_with_the_reference(name, disturbance):
    """The single integrator under max_speed, the unicycle, and both under a seeded disturbance, each
    start with its own disturbance seed: every run as the reference's with that seed."""
    w = api.load_world(SPECS / f"{name}.yaml")
    if disturbance is not None:
        w = _with_disturbance(w, disturbance[1], disturbance[0])
    p = api.plan(api.spec_of_world(w), w)
    T = api.simulation_horizon(p)
    starts = [w.start if s is None else s for s in _STARTS]
    if w.robot.is_unicycle:
        # the reference flies the unicycle slowly (a Python right-hand side): three starts
        del starts[2]
    else:
        # the B/O2 trap: a stall, at the same instant (the unicycle there: see docs/sweeps.md, whose figures
        # were once a chattering of ~1e-7 s steps, the stall instant decided by the last ulp)
        starts.append((12.0, 8.0))
    seeds = [11 + 7 * i for i in range(len(starts))]
    runs = simulate_batch(p.automaton, w, np.array(starts), t_final=T, disturbance_seeds=seeds)
    for s, seed, b in zip(starts, seeds, runs, strict=True):
        ref_world = w
        if w.simulation.disturbance is not None:
            ref_world = _with_disturbance(w, disturbance[1], disturbance[0], seed)
        _agree_loosely(b, simulate(p.automaton, ref_world, x0=s, t_final=T))
        if w.robot.is_unicycle:
            assert b.trajectory.theta is not None and len(b.trajectory.theta) == len(b.trajectory.t)
    assert runs[0].outcome == "done"
    if w.robot.max_speed is not None and disturbance is None:
        assert max(r.peak_speed for r in runs) <= w.robot.max_speed


def test_a_disturbed_run_depends_only_on_its_seed():
    """Runs with their own seeds, alone or among others, in either engine path: bit-identical."""
    w = _with_disturbance(api.load_world(SPECS / "paper_robot.yaml"), 0.2)
    p = api.plan(api.spec_of_world(w), w)
    T = api.simulation_horizon(p)
    alone = simulate_batch(p.automaton, w, np.array([(-13.0, -2.0)]), t_final=T, disturbance_seeds=[5])[0]
    among = simulate_batch(
        p.automaton,
        w,
        np.array([w.start, (-13.0, -2.0), (-13.0, -2.0)]),
        t_final=T,
        disturbance_seeds=[4, 5, 6],
    )
    assert np.array_equal(alone.trajectory.x, among[1].trajectory.x)
    assert alone.events == among[1].events and alone.rhs_evaluations == among[1].rhs_evaluations
    # another seed is another disturbance
    assert not np.array_equal(among[1].trajectory.x[-1], among[2].trajectory.x[-1])
    with pytest.raises(SimulationError, match="disturbance_seeds"):
        simulate_batch(p.automaton, w, np.array([w.start]), t_final=T, disturbance_seeds=[1, 2])


@settings(max_examples=30, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.sampled_from(["random", "constant"]),
    st.floats(0.01, 3.0),
    st.integers(1, 3),
    st.lists(st.floats(-50.0, 50.0), min_size=1, max_size=6),
)
def test_disturbance_rows_are_the_single_run_signals(seed, kind, bound, n, times):
    d = Disturbance(bound, kind, 0)
    rows = disturbance_rows(d, n, [seed, seed + 1])
    t = np.array(times)
    for j, s in enumerate((seed, seed + 1)):
        w = disturbance_signal(Disturbance(bound, kind, s), n)
        got = rows(np.full(t.size, j), t)
        want = np.array([w(float(ti)) for ti in t])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
        assert np.all(np.linalg.norm(got, axis=1) <= bound * (1 + 1e-12))


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(coord, coord, st.floats(-7.0, 7.0)), min_size=1, max_size=6),
    st.lists(st.tuples(st.floats(-40.0, 40.0), st.floats(-40.0, 40.0)), min_size=6, max_size=6),
    st.sampled_from([None, 0.5, 5.0]),
    st.sampled_from([None, 2.0]),
)
def test_robot_laws_in_rows_are_the_closed_loops(states, fields, max_speed, turn):
    """robots.py's drive_rows (the batch engine's) is closed_loop's law, state by state."""
    s = np.array(states)
    u = np.array(fields[: len(s)])
    uni = Unicycle(0.05, max_speed, turn)
    si = SingleIntegrator(2, max_speed)
    for robot, ss in ((uni, s), (si, s[:, :2])):
        got = robot.drive_rows(ss, u)
        for j in range(len(ss)):
            rhs = robot.closed_loop(lambda t, p, j=j: u[j], None)
            np.testing.assert_allclose(got[j], rhs(0.0, ss[j]), rtol=1e-13, atol=1e-13)


def test_random_paper_starts_agree_with_the_reference():
    """The fast subset of benchmarks/bench_agreement.py: 16 random starts of the paper world (seed 7),
    all in one batch, each against its own solve_ivp run (the reference's wall-clock safety net out of
    the way, so only work ends a run): the outcome, events, clearance, nearest obstacle and mode
    timeline. Deep in a δ-shell u_β is stiff and the kernel's floats (the same formulas, another order of
    operations) can make RK45 reject a different step: the evaluation counts then differ by a few steps
    (start 17 of this draw's first 30, 0.004 m from O8: 4334 against 4358) while τ agrees to 1e-7 s."""
    import dataclasses

    from mitlnav import sweep as sw

    w, p, T = _plan(SPECS / "paper.yaml")
    ref_world = dataclasses.replace(w, simulation=dataclasses.replace(w.simulation, max_wall_time=600.0))
    starts = sw.uniform_starts(w, 16, 7)
    runs = simulate_batch(p.automaton, w, starts, t_final=T)
    for s, b in zip(starts, runs, strict=True):
        ref = simulate(p.automaton, ref_world, x0=s, t_final=T)
        assert b.outcome == ref.outcome, (s, b.reason, ref.reason)
        assert b.events.keys() == ref.events.keys()
        for k, v in ref.events.items():
            assert abs(b.events[k] - v) < 1e-6
        assert b.min_clearance == pytest.approx(ref.min_clearance, abs=1e-6)
        assert b.nearest_obstacle == ref.nearest_obstacle
        assert [m.name for m in b.modes] == [m.name for m in ref.modes]
        assert abs(b.rhs_evaluations - ref.rhs_evaluations) <= 0.01 * ref.rhs_evaluations
    # routed from where they start (docs/guidance.md), none of the 16 is trapped behind B ∪ O1 ∪ O2
    assert {b.outcome for b in runs} == {"done"}
    assert any(b.legs for b in runs)  # and guided runs are among those compared
