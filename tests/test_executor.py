"""The executor (mitlnav.Executor): a plan flown tick by tick in someone else's control loop."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mitlnav
from mitlnav import api
from mitlnav.control.executor import Executor, ExecutorError, start_state
from mitlnav.control.plant import Base

SPECS = Path(__file__).resolve().parent.parent / "specs"


def _world(name: str, **robot: object) -> api.World:  # type: ignore[name-defined]
    w = api.load_world(SPECS / f"{name}.yaml")
    return dataclasses.replace(w, robot=dataclasses.replace(w.robot, **robot)) if robot else w


def fly(p, w, rate: float, *, t_end: float | None = None, jitter: float = 0.0, seed: int = 0, x0=None):
    """Our own loop: hold each command exactly (the base's model), ticks ``rate`` Hz apart (± jitter)."""
    ex = Executor(p, w)
    s = start_state(p.automaton, w, w.start if x0 is None else x0)
    base = Base.of(w.robot)
    vel = np.zeros(2 if w.robot.is_unicycle else w.dimension)
    rng = np.random.default_rng(seed)
    T = api.simulation_horizon(p) if t_end is None else t_end
    t, ts, xs, labels, cmds = 0.0, [0.0], [s.copy()], [ex.mode], []
    while t < T:
        c = ex.step(t, s)
        cmds.append(c)
        dt = (1.0 / rate) * (1.0 + jitter * rng.uniform(-1.0, 1.0))
        samples: list[tuple[float, np.ndarray]] = []
        s, vel = base.advance(s, vel, np.array(c.u), t, dt, None, samples)
        labels[-1] = c.mode  # the command's mode holds from its tick on
        for tt, ss in samples:
            ts.append(tt)
            xs.append(ss.copy())
            labels.append(c.mode)
        t += dt
    traj = ex.trajectory(ts, xs)  # the log, labelled with the automaton's modes
    return ex, traj, cmds


def test_the_executor_is_public_and_imports_no_scipy():
    assert mitlnav.Executor is Executor and api.Executor is Executor
    code = "import sys, mitlnav.control.executor; print('scipy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_driven_at_1_khz_it_agrees_with_the_continuous_reference():
    w = _world("paper")
    p = api.plan(api.spec_of_world(w), w)
    ref = api.run(p, w)
    ex, traj, _ = fly(p, w, 1000.0, t_end=14.0)
    assert ex.status == "done"
    for k, v in ref.events.items():
        assert abs(ex.events[k] - v) < 1e-3, (k, ex.events[k], v)
    v = api.check(p.spec, traj, w)
    assert v.satisfied is True and v.robustness >= w.margin


@pytest.mark.parametrize(
    "x0",
    [
        (-7.941, 9.0661),  # A's circle entered between ticks: the switch's lag made up over a period
        (3.1735, 3.0751),  # inside B (avoided until A): u_β ejects the point at once, a stiff flow
    ],
    ids=["switch-between-ticks", "start-inside-B"],
)
def test_at_1_khz_hard_starts_agree_with_the_continuous_reference(x0):
    w = _world("paper")
    p = api.plan(api.spec_of_world(w), w)
    ref = api.run(p, dataclasses.replace(w, start=x0), engine="reference")
    ex, _, _ = fly(p, w, 1000.0, x0=x0, t_end=api.simulation_horizon(p))
    assert ex.status == "done" and ref.outcome == "done"
    want = {k: v for k, v in ref.events.items() if k}
    assert ex.events.keys() == want.keys()
    worst = max(abs(ex.events[k] - v) for k, v in want.items())
    assert worst < 1e-3, (worst, ex.events, want)


def test_the_circle_step_is_the_exact_flow_of_the_continuous_circle_law():
    from mitlnav.control.fields import CircleTask

    rng = np.random.default_rng(4)
    for n in (2, 3):
        for _ in range(20):
            c = rng.normal(size=n)
            task = CircleTask.at(c, c + rng.uniform(0.5, 2.0) * _unit(rng, n), rng.uniform(0.5, 3.0))
            x = c + (task.radius + rng.uniform(-0.3, 0.3)) * _unit(rng, n)
            h = rng.uniform(1e-3, 0.2)
            x1 = x + h * Executor._circle_step(task, x, h)
            y = x.copy()  # the continuous law, RK4 with 2000 steps over h
            k = h / 2000
            for _ in range(2000):
                a = task(0.0, y)
                b = task(0.0, y + 0.5 * k * a)
                cc = task(0.0, y + 0.5 * k * b)
                d = task(0.0, y + k * cc)
                y = y + k * (a + 2 * b + 2 * cc + d) / 6
            assert np.linalg.norm(x1 - y) < 1e-9, (n, h, x1, y)


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


def test_late_and_irregular_ticks_still_fly_the_plan():
    w = _world("paper_robot")
    p = api.plan(api.spec_of_world(w), w)
    ex, traj, cmds = fly(p, w, 20.0, jitter=0.3, seed=3)
    assert ex.status == "done"
    v = api.check(p.spec, traj, w)
    assert v.satisfied is True and v.robustness >= w.margin
    assert all(math.isfinite(c.clearance) and c.clearance > 0.0 for c in cmds)


def test_a_repeated_time_and_a_time_that_goes_backwards_are_refused():
    w = _world("paper_robot")
    p = api.plan(api.spec_of_world(w), w)
    ex = Executor(p, w, start_time=100.0)
    ex.step(100.0, w.start)
    ex.step(100.05, w.start)
    with pytest.raises(ExecutorError, match="repeated time"):
        ex.step(100.05, w.start)
    with pytest.raises(ExecutorError, match="time went backwards"):
        ex.step(100.0, w.start)
    with pytest.raises(ExecutorError, match="not finite"):
        ex.step(float("nan"), w.start)
    with pytest.raises(ExecutorError, match="finite values"):
        ex.step(101.0, [1.0, float("inf")])
    with pytest.raises(ExecutorError, match="finite values"):
        ex.step(101.0, [1.0, 2.0, 3.0])
    ex.step(100.2, w.start)  # after a refusal the executor goes on


def test_a_snapshot_restores_the_whole_state_and_runs_are_deterministic():
    w = _world("paper_robot", control_rate=20.0, latency=0.05)
    p = api.plan(api.spec_of_world(w), w)
    a, b = Executor(p, w), Executor(p, w)
    s = np.array(w.start, dtype=float)
    snap = None
    first: list[tuple[float, ...]] = []
    for k in range(200):
        ca, cb = a.step(k * 0.05, s), b.step(k * 0.05, s)
        assert ca == cb  # deterministic
        if k == 120:
            snap = a.snapshot()
        if k > 120:
            first.append(ca.u)
        s = s + np.array(ca.u) * 0.05
    assert snap is not None and snap.fleet is not None and snap.history
    a.restore(snap)
    again = []
    s2 = None
    # replay the same measurements from tick 121
    s = np.array(w.start, dtype=float)
    c = Executor(p, w)
    for k in range(121):
        cc = c.step(k * 0.05, s)
        s = s + np.array(cc.u) * 0.05
    s2 = s
    for k in range(121, 200):
        ca = a.step(k * 0.05, s2)
        again.append(ca.u)
        s2 = s2 + np.array(ca.u) * 0.05
    assert again == first


def test_commands_say_mode_events_status_funnel_and_clearance():
    w = _world("paper_unicycle", control_rate=20.0)
    p = api.plan(api.spec_of_world(w), w)
    ex, traj, cmds = fly(p, w, 20.0)
    assert ex.status == "done" and cmds[-1].status == "done" and cmds[-1].u == (0.0, 0.0)
    assert all(c.v is not None and c.omega is not None and (c.v, c.omega) == c.u for c in cmds)
    reach = [c for c in cmds if c.mode == "reach:A"]
    task = [c for c in cmds if c.mode == "task:A"]
    assert reach and task
    assert all(c.xi is not None and 0.0 <= c.xi < 1.0 for c in reach) and all(c.xi is None for c in task)
    fired = [c.events for c in cmds if c.events]
    assert [list(e) for e in fired] == [["tau1"], ["tau2"]]  # each τ reported once, at its tick
    assert fired[0]["tau1"] == ex.events["tau1"]
    v = api.check(p.spec, traj, w)
    assert v.satisfied is True and v.robustness >= w.margin


def test_a_deadline_that_passes_is_violated_with_the_reason():
    w = _world("paper_robot")
    p = api.plan(api.spec_of_world(w), w)
    ex = Executor(p, w)
    c = None
    for k in range(250):  # the robot never moves: A's window closes
        c = ex.step(k * 0.05, w.start)
    assert c is not None and c.status == "violated" and "deadline" in c.reason
    assert c.u == (0.0, 0.0)
