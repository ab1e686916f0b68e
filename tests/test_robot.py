"""Real robots (issue 8): the world's robot, margin and disturbance sections, and the simulator's start state."""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from mitlnav import api
from mitlnav.control.simulate import simulate
from mitlnav.errors import WorldError
from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import DEFAULT_MARGIN, DEFAULT_MAX_SPEED, Disturbance, Robot

SPECS = Path(__file__).resolve().parent.parent / "specs"


def paper_data() -> dict:
    return yaml.safe_load((SPECS / "paper.yaml").read_text())


def load(data: dict):
    return world_from_mapping(data, path=SPECS / "paper.yaml", base_dir=SPECS)


def with_(data: dict, **top) -> dict:
    out = copy.deepcopy(data)
    out.update(top)
    return out


# ---------------------------------------------------------------------------------------------------
# the world contract


def test_defaults_are_a_point_robot_with_a_small_nonzero_margin() -> None:
    data = paper_data()
    data.pop("robot")  # paper.yaml says max_speed: null, to reproduce Section V
    w = load(data)
    assert w.robot == Robot() and w.robot.radius == 0.0 and w.robot.max_speed == DEFAULT_MAX_SPEED
    assert not w.robot.sampled and w.robot.control_rate is None  # the continuous-time reference
    assert w.robot.model == "single_integrator" and not w.robot.is_unicycle
    assert w.margin == DEFAULT_MARGIN > 0.0
    assert w.simulation.disturbance is None


def test_robot_margin_and_disturbance_load() -> None:
    data = with_(
        paper_data(),
        robot={"radius": 0.2, "max_speed": 4, "model": "unicycle", "lookahead": 0.05, "max_turn_rate": 6},
        margin=0.02,
    )
    data["simulation"] = {"disturbance": {"bound": 0.2, "kind": "constant", "direction": [3, 4]}}
    w = load(data)
    assert w.robot == Robot(0.2, 4.0, "unicycle", 0.05, 6.0) and w.robot.is_unicycle
    assert w.margin == 0.02
    assert w.simulation.disturbance == Disturbance(0.2, "constant", 0, (0.6, 0.8))


BAD = [
    ({"robot": {"radius": -1}}, "robot.radius", "non-negative"),
    ({"robot": {"raduis": 1}}, "robot.raduis", "did you mean 'radius'"),
    ({"robot": {"model": "unicyle"}}, "robot.model", "did you mean 'unicycle'"),
    ({"robot": {"max_speed": 0}}, "robot.max_speed", "positive"),
    ({"robot": {"lookahead": 0.1}}, "robot.lookahead", "unicycle only"),
    ({"robot": {"model": "unicycle", "lookahead": 0}}, "robot.lookahead", "positive"),
    ({"margin": 0}, "margin", "positive"),
    ({"margni": 0.1}, "margni", "did you mean 'margin'"),
    ({"simulation": {"disturbance": {"kind": "random"}}}, "simulation.disturbance.bound", "missing"),
    ({"simulation": {"disturbance": {"bound": 1, "kind": "gust"}}}, "simulation.disturbance.kind", "gust"),
    ({"simulation": {"disturbance": {"bound": 1, "seed": -2}}}, "simulation.disturbance.seed", "integer"),
    (
        {"simulation": {"disturbance": {"bound": 1, "direction": [1, 0]}}},
        "simulation.disturbance.direction",
        "constant only",
    ),
    (
        {"simulation": {"disturbance": {"bound": 1, "kind": "constant", "direction": [0, 0]}}},
        "simulation.disturbance.direction",
        "non-zero",
    ),
]


@pytest.mark.parametrize(("top", "key", "words"), BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_bad_robot_sections_name_the_key_path(top: dict, key: str, words: str) -> None:
    with pytest.raises(WorldError) as info:
        load(with_(paper_data(), **top))
    assert info.value.key == key
    assert words in info.value.reason


def test_a_unicycle_needs_a_planar_world() -> None:
    data = yaml.safe_load((SPECS / "space.yaml").read_text())
    data["robot"] = {"model": "unicycle"}
    with pytest.raises(WorldError) as info:
        world_from_mapping(data, path=SPECS / "space.yaml", base_dir=SPECS)
    assert info.value.key == "robot.model" and "2-D" in info.value.reason


@pytest.mark.parametrize("path", sorted(SPECS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_example_world_still_loads(path: Path) -> None:
    assert api.load_world(path).margin > 0


# ---------------------------------------------------------------------------------------------------
# the simulator's start state and its idle modes


def test_explicit_start_state_equals_the_world_start(paper_world) -> None:
    w = paper_world
    p = api.plan(api.spec_of_world(w), w)
    a = simulate(p.automaton, w, t_final=28.0)
    b = simulate(p.automaton, w, x0=np.array(w.start), t_final=28.0)
    assert np.array_equal(a.trajectory.x, b.trajectory.x) and a.events == b.events
    c = simulate(p.automaton, w, x0=[-4.0, 10.5], t_final=28.0)
    assert c.trajectory.x[0].tolist() == [-4.0, 10.5] and c.outcome == "done"


def test_idle_modes_hold_position_with_two_samples_whatever_the_horizon(paper_world) -> None:
    w = paper_world
    p = api.plan(api.spec_of_world(w), w)
    r = simulate(p.automaton, w, t_final=1e7)
    done = [i for i, m in enumerate(r.trajectory.mode) if m == "done"]
    assert len(done) == 2 and r.trajectory.t[-1] == 1e7
    assert np.array_equal(r.trajectory.x[done[0]], r.trajectory.x[done[1]])


# ---------------------------------------------------------------------------------------------------
# body radius, margin and speed limit, all the way through


def run_world(w):
    spec = api.spec_of_world(w)
    p = api.plan(spec, w)
    r = api.run(p, w)
    return p, r, api.check(spec, r.trajectory, w)


def fd_speed(traj) -> np.ndarray:
    return np.linalg.norm(np.diff(traj.x, axis=0), axis=1) / np.diff(traj.t)


@pytest.fixture(scope="module")
def paper_robot():
    return run_world(api.load_world(SPECS / "paper_robot.yaml"))


@pytest.fixture(scope="module")
def paper_unicycle():
    return run_world(api.load_world(SPECS / "paper_unicycle.yaml"))


@pytest.mark.parametrize("name", ["paper_robot", "paper_unicycle"])
def test_robot_worlds_keep_margin_and_speed_limit(name, request) -> None:
    p, r, v = request.getfixturevalue(name)
    w = api.load_world(SPECS / f"{name}.yaml")
    assert r.outcome == "done" and v.satisfied is True and api.accepted(r, v)
    assert v.robustness >= w.margin
    assert r.min_clearance >= w.margin  # the body surface's clearance to every obstacle
    assert np.all(fd_speed(r.trajectory) <= w.robot.max_speed)
    assert r.peak_speed <= w.robot.max_speed


def test_unicycle_trajectory_has_a_heading_that_turns(paper_unicycle) -> None:
    _, r, _ = paper_unicycle
    theta = r.trajectory.theta
    assert theta is not None and theta.shape == r.trajectory.t.shape
    assert np.ptp(theta) > 1.0  # it turned around A
    # the body moves along its heading (no side slip) wherever it moves
    dx = np.diff(r.trajectory.x, axis=0)
    moving = np.linalg.norm(dx, axis=1) > 1e-3
    h = np.stack([np.cos(theta[:-1]), np.sin(theta[:-1])], axis=1)
    cross = np.abs(dx[:, 0] * h[:, 1] - dx[:, 1] * h[:, 0])[moving] / np.linalg.norm(dx[moving], axis=1)
    assert np.median(cross) < 0.05


def test_a_point_robot_with_the_default_margin_is_accepted_with_robustness_at_least_the_margin() -> None:
    _, r, v = run_world(api.load_world(SPECS / "paper.yaml"))
    assert api.accepted(r, v) and v.robustness >= 1e-3


SLOW_A = {"center": [0, 0], "radius": 1, "task": {"circle": {"speed": 0.4}}}
TINY_A = {"center": [0, 0], "radius": 0.0009, "task": "hold"}

REFUSED = [
    ({"regions": {"A": TINY_A}}, "regions.A.radius", "not larger than the margin"),
    ({"robot": {"max_speed": 1.9}}, "regions.A.task.circle.speed", "exceeds robot.max_speed"),
    ({"robot": {"radius": 0.2}}, "regions.B", "within the body radius 0.2"),
]


@pytest.mark.parametrize(("top", "key", "words"), REFUSED, ids=[r[1] for r in REFUSED])
def test_infeasible_robot_worlds_are_refused_before_the_run(top, key, words) -> None:
    data = paper_data()
    for k, v in top.items():
        if k == "regions":
            data["regions"].update(v)
        else:
            data[k] = v
    w = load(data)
    with pytest.raises(WorldError) as info:
        api.plan(api.spec_of_world(w), w)
    assert info.value.key == key and words in info.value.reason


def test_a_leg_too_long_for_the_speed_limit_is_refused() -> None:
    from mitlnav.errors import MitlError

    data = paper_data()
    data["robot"] = {"max_speed": 0.5}
    data["regions"]["A"] = SLOW_A
    w = load(data)
    with pytest.raises(MitlError, match="max_speed = 0.5"):
        api.plan(api.spec_of_world(w), w)


def test_old_relative_controller_margin_loads_with_a_deprecation_warning() -> None:
    data = paper_data()
    data["controller"]["margin"] = 0.001
    w = load(data)
    p = api.plan(api.spec_of_world(w), w)
    assert any("controller.margin is deprecated" in x for x in p.warnings)


def test_robustness_below_the_margin_asked_is_not_accepted() -> None:
    # the same run, but the world asks for more than the plan was built for
    import dataclasses

    w = api.load_world(SPECS / "paper.yaml")
    p, r, v = run_world(w)
    demanding = dataclasses.replace(r, margin=0.01)
    assert v.satisfied is True and not api.accepted(demanding, v)


# ---------------------------------------------------------------------------------------------------
# disturbances


@pytest.mark.parametrize("kind", ["random", "constant"])
def test_disturbance_signals_are_bounded_smooth_and_seeded(kind) -> None:
    from mitlnav.control.disturbance import disturbance_signal

    d = Disturbance(0.3, kind, seed=7)  # type: ignore[arg-type]
    w1, w2 = disturbance_signal(d, 3), disturbance_signal(d, 3)
    assert w1 is not None and w2 is not None
    ts = np.linspace(0.0, 50.0, 5001)
    a = np.array([w1(t) for t in ts])
    assert np.array_equal(a, np.array([w2(t) for t in ts]))
    assert np.all(np.linalg.norm(a, axis=1) <= 0.3 + 1e-12)
    assert np.max(np.abs(np.diff(a, axis=0))) < 0.3 * 3.0 * 0.01 * 1.01  # |ẇ| ≤ d·ω_max
    assert disturbance_signal(Disturbance(0.0), 2) is None


@pytest.mark.parametrize("kind", ["random", "constant"])
def test_paper_world_tolerates_a_disturbance_of_0_2(kind) -> None:
    data = paper_data()
    data["simulation"]["disturbance"] = {"bound": 0.2, "kind": kind, "seed": 1}
    _, r, v = run_world(load(data))
    assert api.accepted(r, v) and v.robustness >= 1e-3


def test_obstacles_too_close_for_the_body_are_warned_about() -> None:
    data = paper_data()
    data["robot"] = {"radius": 0.5}
    data["formula"], data["spec"] = "F[0, 10] A & G !O2 & G !O9", None
    del data["spec"]
    w = load(data)
    p = api.plan(api.spec_of_world(w), w)
    assert any("O2 and O9" in x and "cannot pass between them" in x for x in p.warnings)


def test_unicycle_csv_has_a_theta_column_and_checks_the_same(paper_unicycle, tmp_path) -> None:
    from mitlnav.io.trajio import read_csv, write_csv

    _, r, v = paper_unicycle
    path = tmp_path / "uni.csv"
    write_csv(r.trajectory, path)
    assert path.read_text().splitlines()[0] == "t,x1,x2,theta,mode"
    w = api.load_world(SPECS / "paper_unicycle.yaml")
    back = read_csv(path, w)
    assert np.array_equal(back.x, r.trajectory.x)  # the body centre, the checked position
    assert api.check(api.spec_of_world(w), back, w).robustness == pytest.approx(v.robustness)


def test_fast_subset_of_the_robot_study() -> None:
    # benchmarks/bench_robot.py runs 240 worlds; a few here: refused with a reason, or accepted
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from bench_robot import classify, robot_world

    # 10, 26, 37, 41: the exponential funnel (eq. 6) needed more than max_speed on a leg and the
    # saturated robot left it (ξ ≥ 1) before the speed-limited funnel (docs/design.md §4)
    cases = (
        (0, "si2"),
        (1, "si3"),
        (2, "uni"),
        (10, "si2"),
        (26, "uni"),
        (37, "si3"),
        (41, "si2"),
        (41, "uni"),
    )
    for seed, kind in cases:
        outcome, detail = classify(robot_world(seed, kind))
        assert outcome in ("accepted", "refused"), (seed, kind, outcome, detail)


# ---------------------------------------------------------------------------------------------------
# the speed-limited funnel (docs/design.md §4)


def test_a_slow_enough_leg_keeps_the_papers_exponential_funnel() -> None:
    from mitlnav.control.fields import phase_parameters
    from mitlnav.world.model import Ball

    ball = Ball((0.0, 0.0), 1.0)
    free = phase_parameters((6.0, 0.0), ball, 10.0, k=1.0, margin=0.01)
    limited = phase_parameters((6.0, 0.0), ball, 10.0, k=1.0, margin=0.01, max_speed=50.0)
    assert free == limited and free.v == 0.0 and free.t1 == 0.0


def test_a_fast_leg_gets_a_linearly_shrinking_funnel_with_continuous_rho_and_alpha() -> None:
    from mitlnav.control.fields import Attract, phase_parameters
    from mitlnav.world.model import Ball

    ball = Ball((0.0, 0.0), 1.0)
    p = phase_parameters((12.0, 0.0), ball, 8.0, k=1.0, margin=0.01, max_speed=2.0)
    r = 0.99
    # 12 away in 8 s at limit 2: the deepest start whose v = 1.01(12/√ξ − 0.99)/8 fits 0.8·2 is
    # ξ(0) = 0.8 (0.7 needs 1.69, 0.8 needs 1.57); the funnel enters at t1 = τ/1.01, k is kept
    assert p.rho0 == pytest.approx(12.0**2 / 0.8) and p.v == pytest.approx(
        1.01 * (math.sqrt(180.0) - r) / 8.0
    )
    assert p.v <= 0.8 * 2.0 and p.k == 1.0 and p.warnings == ()
    assert p.t1 == pytest.approx(8.0 / 1.01)
    assert p.entry_bound(r) == pytest.approx(p.t1) and p.rho(p.t1) == pytest.approx(r * r)
    eps = 1e-9
    for f in (p.rho, p.alpha):
        assert float(f(p.t1 - eps)) == pytest.approx(float(f(p.t1 + eps)), rel=1e-6)
    s = np.linspace(0.0, 12.0, 400)
    assert np.all(np.diff(p.rho(s)) < 0) and np.all(p.rho(s) > p.rho_inf)
    # α√ρ/2 is the funnel radius' shrink speed: v on the linear part, less after it
    assert np.allclose((p.alpha(s) * np.sqrt(p.rho(s)) / 2)[s < p.t1], p.v)
    assert np.all((p.alpha(s) * np.sqrt(p.rho(s)) / 2)[s > p.t1] <= p.v * (1 + 1e-12))
    # the hot path of u_γ (eq. 15) agrees with the broadcasting one
    a = Attract(np.zeros(2), p, 0.0)
    for t in (0.0, 3.0, p.t1 + 0.5):
        x = np.array([5.0, 1.0])
        assert np.allclose(a(t, x), a(t, x[None, :])[0])


def _saturated_rk4_step(a, t: float, x: np.ndarray, dt: float, limit: float) -> np.ndarray:
    """One classical RK4 step of ẋ = sat(u_γ(t, x)) (the robot flown at most at ``limit``)."""
    from mitlnav.control.robots import saturate

    k1 = saturate(a(t, x), limit)
    k2 = saturate(a(t + dt / 2, x + dt / 2 * k1), limit)
    k3 = saturate(a(t + dt / 2, x + dt / 2 * k2), limit)
    k4 = saturate(a(t + dt, x + dt * k3), limit)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@given(
    e0=st.floats(2.0, 30.0),
    r=st.floats(0.2, 2.0),
    limit=st.floats(0.5, 8.0),
    spare=st.floats(0.01, 3.0),
)
@settings(max_examples=40, deadline=None)
def test_the_saturated_robot_stays_in_the_speed_limited_funnel_and_enters_by_t1(e0, r, limit, spare) -> None:
    # any leg the robot can fly straight at the saturated speed within t1 = τ/(1 + s): it stays
    # inside the funnel (ξ < 1) and enters the aim ball by t1 (the preflight's criterion)
    from mitlnav.control.fields import Attract, phase_parameters
    from mitlnav.world.model import Ball

    ball = Ball((0.0, 0.0), r / 0.99)
    t1_needed = (e0 - r) / limit
    tau = 1.01 * t1_needed * (1.0 + spare) + 1e-6
    p = phase_parameters((e0, 0.0), ball, tau, k=1.0, margin=0.01, max_speed=limit)
    a = Attract(np.zeros(2), p, 0.0)
    x, t, dt = np.array([e0, 0.0]), 0.0, tau / 1500
    t_end = p.t1 if p.v > 0 else tau
    while t < t_end and float(np.hypot(*x)) > r:
        x, t = _saturated_rk4_step(a, t, x, dt, limit), t + dt
        assert float(a.xi(t, x)) < 1.0, (t, x)
    assert float(np.hypot(*x)) <= r, (t, t_end, x)  # entered by t1


def test_a_leg_the_saturated_funnel_cannot_fly_is_refused_with_the_numbers() -> None:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from bench_robot import robot_world

    w = robot_world(48, "si3")  # start → A: 14.6 in 9.07 s needs 1.62, flown at 0.99·1.617
    with pytest.raises(WorldError) as info:
        api.plan(api.spec_of_world(w), w)
    assert info.value.key == "robot.max_speed"
    assert "start → A" in info.value.reason and "needs speed 1.6" in info.value.reason


@given(
    e0=st.floats(2.0, 30.0),
    r=st.floats(0.02, 2.0),
    limit=st.floats(0.5, 8.0),
    spare=st.floats(0.01, 3.0),
)
@settings(max_examples=30, deadline=None)
def test_the_funnel_model_predicts_when_the_saturated_robot_enters(e0, r, limit, spare) -> None:
    # approach_time, the preflight's radial model of u_γ under ‖u‖ ≤ ū, against the field itself
    # integrated finely (RK4 at τ/4000, saturated): the same entry time to 1 % of the window
    from mitlnav.control.fields import Attract
    from mitlnav.plan.funnel import approach_time, phase_parameters
    from mitlnav.world.model import Ball

    ball = Ball((0.0, 0.0), r)
    tau = 1.01 * (e0 - r) / limit * (1.0 + spare) + 1e-6
    p = phase_parameters((e0, 0.0), ball, tau, k=1.0, margin=0.0, max_speed=limit)
    predicted = approach_time(p, e0, r, limit, tau)
    a = Attract(np.zeros(2), p, 0.0)
    x, t, dt = np.array([e0, 0.0]), 0.0, tau / 4000
    while t < tau and float(np.hypot(*x)) > r:
        x, t = _saturated_rk4_step(a, t, x, dt, limit), t + dt
    assert float(np.hypot(*x)) <= r  # entered by τ, and the model says so
    assert predicted == pytest.approx(t, abs=0.01 * tau)
    assert predicted >= (e0 - r) / limit * (1.0 - 1e-9)  # never faster than the limit


def test_the_preflight_walk_predicts_each_legs_arrival_from_its_funnel() -> None:
    # a guided leg into a small via-point ball ends 2–5 % later than its length at ū: the walk
    # predicts the run's switch times (they start from the ball's far side, so never earlier)
    import sys

    from mitlnav.plan.feasibility import leg_speeds

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from bench_robot import robot_world

    w = robot_world(48, "uni")
    w = dataclasses.replace(w, robot=dataclasses.replace(w.robot, max_speed=1.05 * w.robot.max_speed))
    p = api.plan(api.spec_of_world(w), w)  # 5 % faster than the refused world below: it flies
    assert p.example is not None  # the legs flown from the world's start, which the preflight walks
    legs = leg_speeds(p.example, w)
    r = api.run(p, w)
    assert api.accepted(r, api.check(p.spec, r.trajectory, w))
    ends = {m.name: m.end for m in r.modes}
    ahead = 0
    for leg in legs[:3]:  # the three legs to A: two via-points, then A
        at_limit = leg.start + (leg.distance + leg.detour) / (0.99 * w.robot.max_speed)
        assert leg.arrival >= ends[leg.mode] - 2e-3, (leg.mode, leg.arrival, ends[leg.mode])
        assert leg.arrival == pytest.approx(ends[leg.mode], abs=0.02)
        ahead += ends[leg.mode] > at_limit + 0.02
    assert ahead >= 2  # the legs do end later than "as early as the limit allows"


def test_a_late_chain_of_guided_legs_is_refused_up_front() -> None:
    # the world of the study's one failure after a clean preflight (2-D unicycle, seed 48): the
    # three legs to A end at 8.73, not 8.45, and after its turn B's leg needs 7.04 s of its 6.77
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from bench_robot import robot_world

    w = robot_world(48, "uni")
    with pytest.raises(WorldError) as info:
        api.plan(api.spec_of_world(w), w)
    assert info.value.key == "robot.max_speed"
    assert "A → B" in info.value.reason and re.search(r"from t = 10\.[89]\d*,", info.value.reason)


def test_thin_delta_shells_are_warned_about_with_the_binding_pair(paper_plan) -> None:
    # a random world of the study (unicycle, seed 211) whose grown O5 comes within 1.3e-4 of the
    # shrunk workspace: δ of eq. (29) is one per mode, below r̄, so every shell is 1.2e-4 thin and
    # the run stalls at O2's surface, far from O5 (docs/numerics.md §5); the paper world's are not
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from bench_robot import robot_world

    w = robot_world(211, "uni")
    p = api.plan(api.spec_of_world(w), w)
    thin = [x for x in p.warnings if "thin δ-shells" in x]
    assert thin and "O5 against the workspace boundary" in thin[0] and "reach:B" in thin[0]
    assert not any("thin δ-shells" in x for x in paper_plan.warnings)
    # a point robot of the same world has no such pair: no warning
    bare = dataclasses.replace(w, robot=dataclasses.replace(w.robot, radius=0.0, model="single_integrator"))
    assert not any("thin δ-shells" in x for x in api.plan(api.spec_of_world(bare), bare).warnings)


def test_a_unicycle_slows_to_turn_so_its_point_keeps_the_fields_direction() -> None:
    # where ω = u·h⊥/ℓ would pass max_turn_rate, v and ω are scaled down together: ṗ = κ·u
    from mitlnav.control.robots import Unicycle

    uni = Unicycle(0.1, max_speed=5.0, max_turn_rate=2.0)
    u = np.array([0.3, 1.2])  # mostly sideways to the heading θ = 0: ω would be 12 rad/s
    rhs = uni.closed_loop(lambda t, p: u, None)
    s = np.array([1.0, 2.0, 0.0])
    ds = rhs(0.0, s)
    assert abs(ds[2]) == pytest.approx(2.0)
    p_dot = ds[:2] + 0.1 * ds[2] * np.array([-math.sin(s[2]), math.cos(s[2])])
    assert p_dot[0] * u[1] - p_dot[1] * u[0] == pytest.approx(0.0, abs=1e-12)  # parallel to u
    assert p_dot @ u > 0 and np.linalg.norm(p_dot) == pytest.approx(np.linalg.norm(u) * 2.0 / 12.0)
    rows = uni.drive_rows(s[None, :], u[None, :])[0]
    assert np.allclose(rows, ds, rtol=0, atol=1e-15)  # the batch engine's law is the same
    # within the limit nothing changes: ṗ = u exactly
    slow = Unicycle(0.1, max_speed=5.0, max_turn_rate=20.0).closed_loop(lambda t, p: u, None)(0.0, s)
    assert np.allclose(slow[:2] + 0.1 * slow[2] * np.array([0.0, 1.0]), u)


@pytest.mark.parametrize(
    "i, why",
    [
        (377, "turn rate 6.7 rad/s at 8.8 m/s: clipping ω alone ran the point into grown O3"),
        (593, "ℓ = 0.18: a route grown without ℓ went for the gap between grown O4 and O5"),
    ],
)
def test_fast_unicycles_with_slow_turns_are_accepted(i: int, why: str) -> None:
    # worlds of benchmarks/bench_robot.py --stress fast, beyond the study's ranges (max_speed 3–12,
    # turn rate from 5 rad/s, ℓ to 0.2)
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from bench_robot import stress_world

    w = stress_world(i, slow=False)
    p = api.plan(api.spec_of_world(w), w)
    r = api.run(p, w)
    v = api.check(p.spec, r.trajectory, w)
    assert api.accepted(r, v), (why, r.reason, v.robustness)
    assert v.robustness >= w.margin


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_unicycle_log_keeps_its_heading_through_a_write_and_a_read(
    paper_unicycle, tmp_path, suffix
) -> None:
    from mitlnav.io.trajio import read_trajectory, write_trajectory

    _, r, _ = paper_unicycle
    path = tmp_path / f"uni{suffix}"
    write_trajectory(r.trajectory, path)
    w = api.load_world(SPECS / "paper_unicycle.yaml")
    back = read_trajectory(path, w)
    assert back.theta is not None and np.array_equal(back.theta, r.trajectory.theta)
    assert np.array_equal(back.x, r.trajectory.x) and back.mode == r.trajectory.mode


def test_a_bad_heading_cell_is_named_by_its_line(tmp_path) -> None:
    from mitlnav.errors import TrajectoryError
    from mitlnav.io.trajio import read_csv

    path = tmp_path / "bad.csv"
    path.write_text("t,x1,x2,theta,mode\n0,0,0,0.5,\n1,1,0,nan,\n")
    with pytest.raises(TrajectoryError) as info:
        read_csv(path)
    assert info.value.line == 3 and "theta" in info.value.reason
    path.write_text("t,x1,x2,theta\n0,0,0,0.5\n1,1,0,0.25\n")
    assert read_csv(path).theta.tolist() == [0.5, 0.25]
    path.write_text("t,x1,x2\n0,0,0\n1,1,0\n")
    assert read_csv(path).theta is None


def _documented_disturbance_bounds() -> list[tuple[str, str, float]]:
    """The table of the largest disturbance each example world tolerates (docs/studies.md, bench_robot.py)."""
    text = (SPECS.parent / "docs" / "studies.md").read_text(encoding="utf-8")
    table = text[text.index("| world | largest d, smooth random | largest d, constant drift |") :]
    rows: list[tuple[str, str, float]] = []
    for line in table.splitlines()[2:]:
        if not line.startswith("| "):
            break
        name, random_d, constant_d = (c.strip() for c in line.strip("|").split("|"))
        rows += [(name, "random", float(random_d)), (name, "constant", float(constant_d))]
    return rows


DOCUMENTED = _documented_disturbance_bounds()


def test_the_readme_documents_a_bound_for_every_example_world() -> None:
    named = {name for name, _, _ in DOCUMENTED}
    assert named == {"paper.yaml", "paper_robot.yaml", "paper_unicycle.yaml", "chain.yaml", "fig2.yaml"} | {
        "space.yaml",
        "stay.yaml",
    }
    assert all(0.0 < d < 4.0 for _, _, d in DOCUMENTED)


@pytest.mark.parametrize(("name", "kind", "bound"), DOCUMENTED, ids=[f"{n}-{k}" for n, k, _ in DOCUMENTED])
def test_each_example_world_is_accepted_at_its_documented_disturbance_bound(name, kind, bound) -> None:
    # the done-when: with disturbances up to the documented bound, satisfied with robustness ≥ margin
    data = yaml.safe_load((SPECS / name).read_text())
    data.setdefault("simulation", {})["disturbance"] = {"bound": bound, "kind": kind, "seed": 0}
    w = world_from_mapping(data, path=SPECS / name, base_dir=SPECS)
    _, r, v = run_world(w)
    assert api.accepted(r, v), (r.outcome, r.reason, v.robustness)
    assert v.satisfied is True and v.robustness >= w.margin


def test_a_hold_without_a_task_is_held_against_a_disturbance() -> None:
    """C has no task: its hold was u = 0, and a disturbance of 0.2 pushed the robot 5 cm out of C
    during its 2 s hold (done, yet violated). Under a disturbance a hold pulls toward the centre."""
    from mitlnav import sweep as sw

    w = sw.with_disturbance(api.load_world(SPECS / "chain.yaml"), 0.2, "random")
    p = api.plan(api.spec_of_world(w), w)
    sim = dataclasses.replace(
        w.simulation, disturbance=dataclasses.replace(w.simulation.disturbance, seed=457190280)
    )
    w = dataclasses.replace(w, start=(6.025489304127937, 1.6432407212873557), simulation=sim)
    r = api.run(p, w, engine="reference")
    v = api.check(p.spec, r.trajectory, w)
    assert r.outcome == "done" and v.satisfied is True and v.robustness >= w.margin
    tr, t3 = r.trajectory, r.events["tau3"]
    held = (tr.t >= t3) & (tr.t <= t3 + 2.0)
    depth = 1.2 - np.linalg.norm(tr.x[held] - np.array([-2.0, -5.0]), axis=1)
    assert depth.min() >= w.margin
