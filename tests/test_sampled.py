"""Sampled-data execution: the world's control loop (rate, latency, pose error, a lagging base), the
default speed limit, the rate each plan needs, and the engines agreeing on sampled worlds."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from mitlnav import api
from mitlnav.control.batch import simulate_batch
from mitlnav.errors import MitlError, WorldError
from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import DEFAULT_MAX_SPEED

SPECS = Path(__file__).resolve().parent.parent / "specs"
sys.path.insert(0, str(SPECS.parent / "benchmarks"))


def _spec_world(name: str, **robot: object) -> api.World:  # type: ignore[name-defined]
    data = yaml.safe_load((SPECS / f"{name}.yaml").read_text())
    data.setdefault("robot", {}).update(robot)
    return world_from_mapping(data, path=SPECS / f"{name}.yaml", base_dir=SPECS)


def _accepted(w) -> tuple[bool, float, str]:
    p = api.plan(api.spec_of_world(w), w)
    r = api.run(p, w)
    v = api.check(p.spec, r.trajectory, w)
    return api.accepted(r, v), v.robustness, r.reason


@pytest.mark.parametrize(
    "loop",
    [
        {"control_rate": 20},
        {"control_rate": 20, "latency": 0.05, "localization_noise": 0.01},  # one tick late, 1 cm error
        {"control_rate": 10, "response_time": 0.1, "max_accel": 5},  # a lagging base
    ],
)
def test_paper_robot_in_its_control_loop_keeps_the_margin(loop):
    w = _spec_world("paper_robot", **loop)
    ok, rob, why = _accepted(w)
    assert ok, (rob, why)
    assert rob >= w.margin


def test_a_sampled_run_says_how_it_was_flown():
    w = _spec_world("paper_robot", control_rate=20, latency=0.05, localization_noise=0.01)
    p = api.plan(api.spec_of_world(w), w)
    r = api.run(p, w)
    assert r.loop is not None and r.loop.control_rate == 20 and r.loop.ticks == 561
    assert "20 Hz" in r.loop.describe() and "latency 0.05 s" in r.loop.describe()
    # the commands take effect at a tick's time plus the latency; the automaton switches where the
    # executor located the entry, between two of them, and the trace's labels switch there too
    tr = r.trajectory
    assert tr.ticks is not None
    np.testing.assert_allclose(
        (tr.t[tr.ticks] - 0.05) / 0.05, np.round((tr.t[tr.ticks] - 0.05) / 0.05), atol=1e-6
    )
    tau1 = r.events["tau1"]
    assert abs(tau1 / 0.05 - round(tau1 / 0.05)) > 1e-6  # not at a tick
    i = int(np.searchsorted(tr.t, tau1))
    assert (
        tr.t[i] == pytest.approx(tau1, abs=1e-12) and tr.mode[i] == "task:A" and tr.mode[i - 1] == "reach:A"
    )
    assert set(r.trajectory.mode) >= {"reach:A", "task:A", "reach:B", "task:B", "done"}
    # the continuous-time reference says nothing of a loop
    assert (
        api.run(p, dataclasses.replace(w, robot=dataclasses.replace(w.robot, control_rate=None))).loop is None
    )


def test_the_unicycle_flies_in_its_loop():
    w = _spec_world("paper_unicycle", control_rate=20, latency=0.05, localization_noise=0.005)
    ok, rob, why = _accepted(w)
    assert ok, (rob, why)


def test_a_sampled_world_needs_a_speed_limit_and_loop_keys_need_a_rate():
    with pytest.raises(WorldError, match="needs a speed limit") as e:
        _spec_world("paper", control_rate=20)
    assert e.value.key == "robot.max_speed"
    with pytest.raises(WorldError, match="give robot.control_rate") as e:
        _spec_world("paper_robot", latency=0.05)
    assert e.value.key == "robot.latency"
    with pytest.raises(WorldError, match="positive"):
        _spec_world("paper_robot", control_rate=0)


def test_a_world_without_a_speed_limit_gets_the_default_and_may_opt_out():
    data = {
        "formula": "F[0, 0.1] A",
        "workspace": {"radius": 20},
        "start": [0, 0],
        "regions": {"A": {"center": [10, 0], "radius": 1}},
    }
    w = world_from_mapping(data, path="<w>")
    assert w.robot.max_speed == DEFAULT_MAX_SPEED
    with pytest.raises(MitlError, match="max_speed"):  # 9 m in 0.1 s: no robot at 2 m/s
        api.plan(api.spec_of_world(w), w)
    free = world_from_mapping({**data, "robot": {"max_speed": None}}, path="<w>")
    assert free.robot.max_speed is None
    api.plan(api.spec_of_world(free), free)  # the paper's unbounded robot: planned


def test_a_loop_slower_than_a_leg_needs_is_refused_naming_the_leg_and_the_rate():
    w = _spec_world("paper_robot", control_rate=0.5)
    with pytest.raises(WorldError) as e:
        api.plan(api.spec_of_world(w), w)
    assert e.value.key == "robot.control_rate"
    assert "needs at least" in e.value.reason and "Hz" in e.value.reason and "mode " in e.value.reason


def test_the_batch_engine_flies_a_sampled_world_as_simulate_does():
    w = _spec_world("paper_robot", control_rate=20, latency=0.05, localization_noise=0.01)
    p = api.plan(api.spec_of_world(w), w)
    T = api.simulation_horizon(p)
    starts = np.array([w.start, (-12.0, -3.0), (9.0, -9.0)])
    runs = simulate_batch(p.automaton, w, starts, t_final=T, disturbance_seeds=[0, 0, 0])
    for s, b in zip(starts, runs, strict=True):
        ref = api.run(p, dataclasses.replace(w, start=tuple(s)))
        assert b.outcome == ref.outcome and b.events == ref.events
        assert np.array_equal(b.trajectory.x, ref.trajectory.x)


def _two_d_examples() -> list[str]:
    out = []
    for path in sorted(SPECS.glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        if len(data.get("start", [])) == 2:
            out.append(path.stem)
    return out


@pytest.mark.parametrize("name", _two_d_examples())
def test_every_two_d_example_flies_as_a_unicycle_continuous_and_sampled(name):
    data = yaml.safe_load((SPECS / f"{name}.yaml").read_text())
    robot = dict(data.get("robot") or {})
    speed = robot.get("max_speed", DEFAULT_MAX_SPEED) or 3.0
    for loop in ({}, {"control_rate": 20}):
        robot.update({"model": "unicycle", "max_speed": speed, **loop})
        data["robot"] = robot
        w = world_from_mapping(data, path=SPECS / f"{name}.yaml", base_dir=SPECS)
        try:
            p = api.plan(api.spec_of_world(w), w)
        except MitlError:
            continue  # refused with a reason: fine; a traceback is not
        r = api.run(p, w)
        assert r.outcome in ("done", "violated", "stalled", "failed")
        api.check(p.spec, r.trajectory, w)


@pytest.mark.parametrize("i", [0, 4, 8, 13, 17, 22])
def test_a_fast_subset_of_the_sampled_study_is_accepted_or_refused(i):
    """benchmarks/bench_sampled.py's worlds: 2-D and 3-D single integrator and unicycle, 10–50 Hz,
    0–2 ticks of latency, pose errors up to a third of the margin, a lagging base for some."""
    from bench_sampled import classify

    _, _, outcome, detail, loop = classify(i)
    assert outcome in ("accepted", "refused", "skipped"), (i, outcome, detail, loop)
