"""Controllers: eqs. (7)–(32) checked by derivation, finite differences, properties and closed-loop runs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import solve_ivp
from worlds import random_sphere_world

from mitlnav.control.fields import (
    XI_MAX,
    Attract,
    CircleTask,
    ConvergeTask,
    HoldTask,
    PhaseParameters,
    Repel,
    Sum,
    check_phase,
    controller_bound,
    fixed_normal,
    phase_parameters,
    task_field,
)
from mitlnav.world.geometry import mode_delta
from mitlnav.world.loader import load_world
from mitlnav.world.model import Ball, Circle, Converge, Hold, Phase, World

SPECS = Path(__file__).resolve().parent.parent / "specs"
PAPER = load_world(SPECS / "paper.yaml")


def random_repel(rng: np.random.Generator, n: int, m: int = 4, *, band: bool = True) -> Repel:
    goal = rng.normal(size=n) * 3.0
    centres = rng.normal(size=(m, n)) * 5.0
    radii = 0.5 + rng.random(m) * 1.5
    return Repel(goal, centres, radii, delta=float(0.2 + rng.random()), band=band)


def paper_repel(goal: str, *, band: bool = True, extra: tuple[str, ...] = ()) -> Repel:
    names = (*PAPER.obstacles, *extra)
    delta = mode_delta(PAPER, list(names), goal)
    return Repel.around(
        PAPER.ball(goal).center, [PAPER.ball(k) for k in names], delta, band=band, names=names
    )


def beta_brute(x: np.ndarray, goal: np.ndarray, p: np.ndarray) -> float:
    """β of eq. (26) by brute force: the squared distance from p to the segment [x, x_d]."""
    lam = np.linspace(0.0, 1.0, 20_001)
    pts = x[None, :] + lam[:, None] * (goal - x)[None, :]
    return float(np.min(np.sum((pts - p) ** 2, axis=1)))


# ---------------------------------------------------------------------------------------------------
# β and ∇β (eqs. 26–30)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_beta_is_the_squared_distance_to_the_segment(n: int) -> None:
    rng = np.random.default_rng(n)
    for _ in range(20):
        field = random_repel(rng, n)
        x = rng.normal(size=n) * 6.0
        got = field.beta(x)
        want = [beta_brute(x, field.goal, p) for p in field.centres]
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_grad_beta_eq30_equals_central_differences(n: int) -> None:
    """Eq. (30) is the true gradient of β (docs/numerics.md §5)."""
    rng = np.random.default_rng(100 + n)
    h = 1e-6
    checked = {"λ=0": 0, "0<λ<1": 0, "λ=1": 0}
    for _ in range(300):
        field = random_repel(rng, n)
        x = rng.normal(size=n) * 6.0
        grad = field.grad_beta(x)
        fd = np.empty_like(grad)
        for j in range(n):
            step = np.zeros(n)
            step[j] = h
            fd[:, j] = (field.beta(x + step) - field.beta(x - step)) / (2 * h)
        np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-5)
        q, e = x - field.centres, x - field.goal
        lam = (q @ e) / (e @ e)
        checked["λ=0"] += int(np.sum(lam < 0))
        checked["0<λ<1"] += int(np.sum((lam > 0) & (lam < 1)))
        checked["λ=1"] += int(np.sum(lam > 1))
    assert all(v > 20 for v in checked.values()), checked  # every branch of (30) was exercised


def test_grad_beta_vanishes_on_the_ray_and_the_perpendicular_term_acts_there() -> None:
    """On Mᵢ, βᵢ = 0 and ∇βᵢ = 0: only the ⊥ term of eq. (29) repels (docs/paper.md §8)."""
    field = paper_repel("A", band=False)
    x = np.array([0.0, -7.0 - 3.0 - 0.1])  # behind O4 as seen from x_a = 0: on M_O4
    i = list(PAPER.obstacles).index("O4")
    assert field.beta(x)[i] == pytest.approx(0.0, abs=1e-20)
    np.testing.assert_allclose(field.grad_beta(x)[i], 0.0, atol=1e-12)
    u = field.per_obstacle(x)[i]
    assert np.linalg.norm(u) > 1.0 and abs(u @ (x - field.goal)) < 1e-9 * np.linalg.norm(u)


# ---------------------------------------------------------------------------------------------------
# u_β properties


@st.composite
def repel_and_points(draw: st.DrawFn) -> tuple[Repel, np.ndarray]:
    n = draw(st.sampled_from([2, 3, 4]))
    m = draw(st.integers(0, 4))
    coords = st.floats(-8, 8, allow_nan=False, allow_infinity=False)
    goal = draw(arrays(np.float64, n, elements=coords))
    centres = draw(arrays(np.float64, (m, n), elements=coords))
    radii = draw(arrays(np.float64, m, elements=st.floats(0.1, 3.0)))
    delta = draw(st.floats(0.01, 2.0))
    band = draw(st.booleans())
    field = Repel(goal, centres, radii, delta, band=band)
    pts = draw(arrays(np.float64, (8, n), elements=coords))
    # also the special points: the goal, obstacle centres, points on the rays and on the surfaces
    special = [goal]
    for p, r in zip(centres, radii, strict=True):
        w = p - goal
        w = w / np.linalg.norm(w) if np.linalg.norm(w) > 0 else np.eye(n)[0]
        special += [p, p + w * r, p + w * (r + delta / 2), p + w * r * 0.5]
    return field, np.vstack([pts, *special])


@given(repel_and_points())
def test_u_beta_never_increases_the_distance_to_the_goal(case: tuple[Repel, np.ndarray]) -> None:
    """u_β·(x − x_d) ≤ 0 everywhere, incl. inside obstacles (property 2, the key to Prop. 5).

    Rounding makes the product a few ulps of ‖u_β‖‖x − x_d‖ at worst, and ‖u_β‖ reaches 1e12
    inside obstacles, so the bound is relative.
    """
    field, x = case
    u = field(0.0, x)
    e = x - field.goal
    dot = np.sum(u * e, axis=-1)
    scale = np.linalg.norm(u, axis=-1) * np.linalg.norm(e, axis=-1)
    assert np.all(dot <= 1e-12 * np.maximum(1.0, scale))


@given(repel_and_points())
def test_u_beta_is_finite_everywhere_and_never_pushes_into_an_obstacle(
    case: tuple[Repel, np.ndarray],
) -> None:
    """No NaN/inf anywhere (inside obstacles, at x_d, at centres, on rays); (x − pᵢ)·u_βᵢ ≥ 0 (property 3).

    The ⊥ term is exactly orthogonal to x − pᵢ only on the exact ray; within 1e-9·‖x − pᵢ‖ of it the
    fixed direction is used (controllers.Repel), so the bound is 1e-8 relative there.
    """
    field, x = case
    terms = field.per_obstacle(x)
    assert np.all(np.isfinite(terms)) and np.all(np.isfinite(field(0.0, x)))
    q = x[:, None, :] - field.centres
    radial = np.sum(q * terms, axis=-1)
    assert np.all(
        radial >= -1e-8 * np.maximum(1.0, np.linalg.norm(terms, axis=-1) * np.linalg.norm(q, axis=-1))
    )
    np.testing.assert_array_equal(field(0.0, field.goal), 0.0)


def test_u_beta_is_local_to_the_delta_shell() -> None:
    rng = np.random.default_rng(7)
    field = random_repel(rng, 3)
    x = rng.normal(size=(5000, 3)) * 8.0
    far = np.all(np.linalg.norm(x[:, None, :] - field.centres, axis=-1) >= field.radii + field.delta, axis=1)
    assert far.sum() > 100
    np.testing.assert_array_equal(field(0.0, x[far]), 0.0)
    near = (field.clearance(x) > 0) & (field.clearance(x) < field.delta * 0.5)
    assert np.all(np.linalg.norm(field(0.0, x[near]), axis=-1) > 0)


def test_sigma_switch_is_c1_at_both_ends() -> None:
    """σ of eq. (29) recovered from u_β: the cubic 2s³ − 3s² + 1 (s = dᵢ/δᵢ), with σ' = 0 at both ends."""
    field = Repel(np.array([-10.0, 0.0]), np.array([[0.0, 0.0]]), np.array([1.0]), delta=0.5, band=False)
    delta_i = 0.5 * (0.5 + 2.0)
    # on the side facing the goal λ̃ < 0, so ∇β = 2(x − p) and u = σ/d·2(x − p) exactly
    radius = np.linspace(1.0 + 1e-6, 1.5 - 1e-6, 201)
    x = np.stack([-radius, np.zeros_like(radius)], axis=-1)
    d = radius**2 - 1.0
    sigma = -field(0.0, x)[:, 0] * d / (2.0 * radius)
    s = d / delta_i
    np.testing.assert_allclose(sigma, 2 * s**3 - 3 * s**2 + 1, atol=1e-9)

    def sigma_at(dd: np.ndarray) -> np.ndarray:
        r = np.sqrt(1.0 + dd)
        return -field(0.0, np.stack([-r, np.zeros_like(r)], axis=-1))[:, 0] * dd / (2.0 * r)

    h = 1e-5
    inner = sigma_at(np.array([h, 2 * h]))
    outer = sigma_at(np.array([delta_i - 2 * h, delta_i - h]))
    assert abs(inner[1] - inner[0]) / h < 1e-3 and abs(outer[1] - outer[0]) / h < 1e-3  # σ' → 0 at both ends
    assert np.min(np.diff(sigma) / np.diff(d)) < -1.0  # and it does switch in between
    assert np.all(field(0.0, np.array([[-1.5, 0.0], [-2.0, 0.0]])) == 0.0)


def test_clearance() -> None:
    field = paper_repel("A")
    assert field.clearance(np.array(PAPER.start)) == pytest.approx(
        min(math.dist(PAPER.start, o.ball.center) - o.ball.radius for o in PAPER.obstacles.values())
    )
    assert field.clearance(np.array([0.0, 5.0])) == pytest.approx(-3.0)
    empty = Repel(np.zeros(2), np.zeros((0, 2)), np.zeros(0), 0.1)
    assert np.all(np.isinf(empty.clearance(np.zeros((3, 2))))) and np.all(empty(0.0, np.ones((3, 2))) == 0)


def test_fixed_normal_is_orthonormal_and_deterministic() -> None:
    rng = np.random.default_rng(3)
    for n in (2, 3, 5, 8):
        for _ in range(20):
            w = rng.normal(size=n)
            v = fixed_normal(w)
            assert abs(np.linalg.norm(v) - 1) < 1e-12 and abs(v @ w) < 1e-12 * np.linalg.norm(w)
            np.testing.assert_array_equal(v, fixed_normal(w))
    np.testing.assert_allclose(fixed_normal([2.0, 0.0]), [0.0, 1.0])  # +90° in 2-D
    np.testing.assert_allclose(fixed_normal([1.0, 2.0, 0.0]), [0.0, 0.0, 1.0])  # smallest |component|


# ---------------------------------------------------------------------------------------------------
# u_γ (eqs. 5–19)


def test_attract_realises_the_xi_dynamics_eq19() -> None:
    """Along ẋ = u_γ, ξ̇ = −2kε(ξ)ξ (eq. 19): finite differences of ξ(t, x(t))."""
    rng = np.random.default_rng(11)
    for n in (2, 3, 5):
        for _ in range(10):
            centre = rng.normal(size=n)
            params = PhaseParameters(
                rho0=50.0, rho_inf=0.01, l=float(rng.uniform(0.2, 2.0)), k=float(rng.uniform(0.1, 3))
            )
            f = Attract(centre, params, t0=1.0)
            t, h = float(rng.uniform(1.0, 3.0)), 1e-6
            direction = rng.normal(size=n)
            radius = math.sqrt(float(rng.uniform(0.01, 0.95)) * float(params.rho(t - 1.0)))
            x = centre + radius * direction / np.linalg.norm(direction)  # inside the funnel
            xi0 = f.xi(t, x)
            dxi = (f.xi(t + h, x + h * f(t, x)) - f.xi(t - h, x - h * f(t, x))) / (2 * h)
            assert dxi == pytest.approx(-2 * params.k * -math.log1p(-xi0) * xi0, rel=1e-5, abs=1e-9)


def test_attract_is_finite_outside_the_funnel_and_exposes_xi() -> None:
    params = PhaseParameters(rho0=4.0, rho_inf=1e-9, l=1.0, k=1.0)
    f = Attract(np.zeros(2), params)
    x = np.array([[3.0, 0.0], [2.0, 0.0], [1e6, -1e6], [0.0, 0.0]])
    u = f(0.0, x)
    assert np.all(np.isfinite(u))
    xi = f.xi(0.0, x)
    assert xi[0] > 1 and xi[1] == pytest.approx(1.0) and xi[3] == 0
    # saturated: ε(XI_MAX) ≈ 27.6, still pointing at the centre
    assert np.all(np.sum(u[:3] * x[:3], axis=-1) < 0)
    gain = np.linalg.norm(u[0]) / 3.0
    assert gain == pytest.approx(-math.log1p(-XI_MAX) + 0.5 * float(params.alpha(0.0)))
    np.testing.assert_array_equal(u[3], 0.0)
    assert np.all(np.isfinite(f(1e4, x)))  # ρ → ρ∞ far in the future


def test_rho_and_alpha() -> None:
    p = PhaseParameters(rho0=270.0, rho_inf=1e-9, l=0.8, k=1.0)
    assert float(p.rho(0.0)) == 270.0 and float(p.alpha(0.0)) == pytest.approx(0.8 * (270 - 1e-9) / 270)
    h = 1e-6
    for s in (0.0, 1.0, 5.0):
        drho = (p.rho(s + h) - p.rho(s - h)) / (2 * h)
        assert float(p.alpha(s)) == pytest.approx(float(-drho / p.rho(s)), rel=1e-6)
    assert p.entry_bound(1.0) == pytest.approx(math.log(270 / (1 - 1e-9)) / 0.8)


# ---------------------------------------------------------------------------------------------------
# parameters (eqs. 7–9, docs/numerics.md §4)


@given(
    st.integers(2, 5).flatmap(lambda n: arrays(np.float64, n, elements=st.floats(-20, 20))),
    st.floats(0.05, 5.0),
    st.floats(0.1, 60.0),
    st.floats(0.0, 0.1),
)
def test_phase_parameters_satisfy_eqs_7_to_9(
    x0: np.ndarray, radius: float, tau: float, margin: float
) -> None:
    ball = Ball(tuple(0.0 for _ in x0), radius)
    p = phase_parameters(x0, ball, tau, k=1.0, margin=margin)
    r2 = (radius * (1 - margin)) ** 2
    gamma0 = float(x0 @ x0)
    assert p.rho0 > gamma0 or gamma0 == 0.0  # (7)
    assert p.rho0 >= gamma0 / 0.5 - 1e-9  # ξ(0) ≤ 1/2
    assert 0.0 < p.rho_inf < r2  # (8)
    assert p.l >= math.log((p.rho0 - p.rho_inf) / (r2 - p.rho_inf)) / tau  # (9) at r′
    assert float(p.rho(tau)) <= r2 * (1 + 1e-12)  # the funnel is inside the guard ball by the deadline
    assert p.entry_bound(radius * (1 - margin)) <= tau * (1 + 1e-12)
    assert check_phase(p, x0, ball, tau) == [] and p.warnings == ()


def test_cdc_override_for_a_passes_with_tau_7() -> None:
    """The CDC's l_A = 0.8 is eq. (9) with τ = t_u − t_a = 7 (docs/paper.md §5): (1/τ)·ln((ρ0 − ρ∞)/(r² − ρ∞))
    = ln(270)/7 = 0.79977 ≤ 0.8, so the check passes at τ = 7 and fails just below τ = ln(270)/0.8 = 6.9980."""
    a = PAPER.ball("A")
    cdc = Phase(270.0, 1e-9, 0.8)
    assert check_phase(cdc, PAPER.start, a, 7.0) == []
    assert check_phase(cdc, PAPER.start, a, 6.9985) == []
    (late,) = check_phase(cdc, PAPER.start, a, 6.9975)
    assert late.startswith("eq. (9) fails") and "0.800" in late
    p = phase_parameters(PAPER.start, a, 7.0, k=1.0, margin=1e-3, override=Phase(270.0, 1e-9, 0.8))
    assert p.warnings == () and (p.rho0, p.rho_inf, p.l) == (270.0, 1e-9, 0.8)
    # (7) holds from anywhere in W: 270 > r_W² = 225
    assert check_phase(Phase(270.0, 1e-9, 0.8), [15.0, 0.0], a, 7.0) == []


def test_cdc_override_violations_are_reported() -> None:
    a = PAPER.ball("A")
    p = phase_parameters(PAPER.start, a, 6.0, k=1.0, margin=1e-3, override=Phase(270.0, 1e-9, 0.8))
    assert len(p.warnings) == 1 and "eq. (9)" in p.warnings[0] and "τ = 6" in p.warnings[0]
    p = phase_parameters(PAPER.start, a, 7.0, k=1.0, margin=1e-3, override=Phase(100.0, 2.0, 0.8))
    assert any("eq. (7)" in w for w in p.warnings) and any("eq. (8)" in w for w in p.warnings)
    # phase B: l = 0.35 needs ln(83)/0.35 = 12.63 s (so it was computed from the time left at the switch)
    b = PAPER.ball("B")
    ok = phase_parameters([-4, 11], b, 12.7, k=1.0, margin=1e-3, override=Phase(332.0, 1e-9, 0.35))
    late = phase_parameters([-4, 11], b, 10.0, k=1.0, margin=1e-3, override=Phase(332.0, 1e-9, 0.35))
    assert ok.warnings == () and any("eq. (9)" in w for w in late.warnings)


@pytest.mark.parametrize("tau", [0.0, -1.0])
def test_no_time_left_is_an_error(tau: float) -> None:
    with pytest.raises(ValueError, match="deadline .* has already passed"):
        phase_parameters([1.0, 1.0], Ball((0.0, 0.0), 0.5), tau, k=1.0, margin=1e-3)


def test_controller_bound_bounds_u_gamma_along_the_run() -> None:
    """(kε₀ + ᾱ/2)√ρ0 bounds ‖u_γ‖ (docs/numerics.md §4), and is reached at t = 0 when ξ₀ is large."""
    x0 = np.array([6.0, -8.0])
    p = phase_parameters(x0, Ball((0.0, 0.0), 1.0), 5.0, k=1.0, margin=1e-3)
    f = Attract(np.zeros(2), p)
    sol = solve_ivp(f, (0, 5), x0, rtol=1e-9, atol=1e-12, max_step=0.01)
    speeds = np.array([np.linalg.norm(f(t, x)) for t, x in zip(sol.t, sol.y.T, strict=True)])
    bound = controller_bound(p, x0)
    assert speeds.max() <= bound
    assert controller_bound(p, x0, np.zeros(2)) == bound
    paper_23 = (p.k * -math.log1p(-p.gamma0 / p.rho0) + p.l * (p.rho0 - p.rho_inf) / p.rho0) * math.sqrt(
        p.rho0
    )
    assert bound < paper_23  # tighter than eq. (23)


# ---------------------------------------------------------------------------------------------------
# tasks (Section V)


def test_circle_task_is_the_papers_law_in_2d() -> None:
    x = np.array([0.3, -0.8])
    task = CircleTask.at([0.0, 0.0], x, speed=2.0)
    want = 2.0 * np.array([[0.0, 1.0], [-1.0, 0.0]]) @ x / np.linalg.norm(x)
    np.testing.assert_allclose(task(0.0, x), want, atol=1e-15)  # on the circle: no radial correction
    ccw = CircleTask.at([0.0, 0.0], x, speed=2.0, direction="counterclockwise")
    np.testing.assert_allclose(ccw(0.0, x), -want, atol=1e-15)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_circle_task_keeps_radius_and_speed(n: int) -> None:
    rng = np.random.default_rng(n)
    centre = rng.normal(size=n)
    x0 = centre + rng.normal(size=n)
    task = CircleTask.at(centre, x0, speed=2.0)
    sol = solve_ivp(task, (0, 3), x0, rtol=1e-9, atol=1e-12, max_step=0.01)
    r = np.linalg.norm(sol.y.T - centre, axis=-1)
    np.testing.assert_allclose(r, task.radius, rtol=1e-6)
    speed = np.linalg.norm(task(0.0, sol.y.T), axis=-1)
    np.testing.assert_allclose(speed, 2.0, rtol=1e-6)
    plane = np.stack([task.u1, task.u2])
    offsets = sol.y.T - centre
    np.testing.assert_allclose(offsets - (offsets @ plane.T) @ plane, 0.0, atol=1e-6)
    if n == 2:  # clockwise: the angle decreases
        ang = np.unwrap(np.arctan2(offsets[:, 1], offsets[:, 0]))
        assert ang[-1] - ang[0] == pytest.approx(-2.0 * 3 / task.radius, rel=1e-5)


def test_circle_task_corrects_radial_drift() -> None:
    task = CircleTask.at([0.0, 0.0], [1.0, 0.0], speed=2.0)
    out, inn = task(0.0, np.array([1.2, 0.0])), task(0.0, np.array([0.8, 0.0]))
    assert out[0] < 0 < inn[0]


def test_converge_task_arrives_in_finite_time() -> None:
    """−k_b√‖e‖ê from ‖e‖ = 2 with k_b = (2/3)√2 arrives in 2√2/k_b = 3 s = t_b (docs/paper.md §5)."""
    task = ConvergeTask(np.array([3.0, 4.0]), 2.0 / 3.0 * math.sqrt(2.0))
    x0 = np.array([3.0, 6.0])
    np.testing.assert_allclose(task(0.0, x0), [0.0, -task.gain * math.sqrt(2.0)])
    np.testing.assert_array_equal(task(0.0, np.array([3.0, 4.0])), 0.0)
    sol = solve_ivp(task, (0, 2.9), x0, rtol=1e-10, atol=1e-12, max_step=0.01)
    # exact solution: ‖e(t)‖ = (√2 − k_b t / 2)²
    assert np.linalg.norm(sol.y[:, -1] - [3.0, 4.0]) == pytest.approx(
        (math.sqrt(2) - task.gain * 2.9 / 2) ** 2, rel=1e-4
    )


def test_task_field_dispatch() -> None:
    assert isinstance(task_field(Hold(), [0, 0], [1, 0]), HoldTask)
    assert isinstance(task_field(None, [0, 0], [1, 0]), HoldTask)
    assert isinstance(task_field(Converge(1.0), [0, 0], [1, 0]), ConvergeTask)
    c = task_field(Circle(2.0, "counterclockwise"), [0, 0], [0.5, 0])
    assert isinstance(c, CircleTask) and c.radius == 0.5 and not c.clockwise


# ---------------------------------------------------------------------------------------------------
# vectorisation and composition


def _fields() -> list[tuple[object, int]]:
    rng = np.random.default_rng(5)
    out: list[tuple[object, int]] = []
    for n in (2, 3):
        rep = random_repel(rng, n)
        att = Attract(rep.goal, PhaseParameters(50.0, 0.01, 1.0, 1.0))
        fields = [
            rep,
            random_repel(rng, n, band=False),
            att,
            CircleTask.at(rep.goal, rep.goal + 1.0, 2.0),
            ConvergeTask(rep.goal, 1.0),
            HoldTask(),
            Sum(att, rep),
        ]
        out += [(f, n) for f in fields]
    return out


@pytest.mark.parametrize(
    ("f", "n"), _fields(), ids=lambda v: type(v).__name__ if not isinstance(v, int) else f"n{v}"
)
def test_batch_equals_per_point(f, n: int) -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(size=(4, 5, n)) * 6.0
    batch = f(0.7, x)
    assert batch.shape == x.shape and np.all(np.isfinite(batch))
    for idx in np.ndindex(4, 5):
        np.testing.assert_allclose(batch[idx], f(0.7, x[idx]), rtol=1e-12, atol=1e-12)


def test_sum_flattens_and_adds() -> None:
    rng = np.random.default_rng(2)
    rep = random_repel(rng, 2)
    att = Attract(rep.goal, PhaseParameters(50.0, 0.01, 1.0, 1.0))
    s = Sum(att, Sum(rep, HoldTask()))
    assert s.fields[:2] == (att, rep) and isinstance(s.fields[2], HoldTask)
    x = rng.normal(size=(10, 2))
    np.testing.assert_allclose(s(0.3, x), att(0.3, x) + rep(0.3, x))


# ---------------------------------------------------------------------------------------------------
# closed loop: Prop. 5 in random sphere worlds, and the paper's world


def _reach(
    world: World, goal: str, avoided: list[str], x0: np.ndarray, tau: float, *, band: bool = True
) -> tuple[bool, float, float, int]:
    ball = world.ball(goal)
    margin = world.margin / ball.radius  # the guard's depth, relative
    params = phase_parameters(x0, ball, tau, k=world.controller.k, margin=margin)
    rep = Repel.around(
        ball.center, [world.ball(k) for k in avoided], mode_delta(world, avoided, goal), band=band
    )
    field = Sum(Attract(np.array(ball.center), params), rep)
    r_guard = ball.radius * (1 - margin)
    calls = [0]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        calls[0] += 1
        return field(t, x)

    def guard(t: float, x: np.ndarray) -> float:
        return float(np.linalg.norm(x - np.asarray(ball.center)) - r_guard)

    guard.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0, tau), x0, rtol=1e-8, atol=1e-10, max_step=0.05, events=guard, dense_output=True)
    ts = np.union1d(np.linspace(0, sol.t[-1], 20001), sol.t)
    xs = sol.sol(ts).T
    return bool(sol.t_events[0].size), float(sol.t[-1]), float(rep.clearance(xs).min()), calls[0]


@pytest.mark.parametrize(("seed", "n"), [(0, 2), (1, 2), (2, 2), (3, 3), (4, 3), (5, 4)])
def test_funnel_reaches_the_goal_in_time_without_collision(seed: int, n: int) -> None:
    """u_γ + u_β (eq. 31) from the random start: A (avoiding B too) and then B, by the deadlines."""
    world = random_sphere_world(seed, n=n, n_obstacles=6)
    obstacles = list(world.obstacles)
    x0 = np.array(world.start)
    for goal, avoided, tau in (("A", [*obstacles, "B"], 5.0), ("B", obstacles, 5.0)):
        reached, t, clearance, _ = _reach(world, goal, avoided, x0, tau)
        assert reached and t < tau and clearance > 0.0, (goal, t, clearance)


@pytest.mark.parametrize("start", [[0.0, -12.0], [-12.0, 6.0]])
def test_band_keeps_clearance_from_a_ray_start(start: list[float]) -> None:
    """A start ON a ray (M_O4 / M_O3 for goal A, docs/paper.md §8) neither collides nor stalls.

    This is the measurement behind the default ``band=True``: the band keeps the clearance an order
    of magnitude above the paper's field (no band) with fewer right-hand-side evaluations.
    """
    obstacles = list(PAPER.obstacles)
    x0 = np.array(start)
    with_band = _reach(PAPER, "A", obstacles, x0, 7.0, band=True)
    without = _reach(PAPER, "A", obstacles, x0, 7.0, band=False)
    assert with_band[0] and with_band[1] < 7.0
    assert with_band[2] > 1e-3 and with_band[2] > 10 * without[2] > 0
    assert with_band[3] < 5000 and with_band[3] < without[3]


def test_paper_task_modes_keep_the_region_with_u_beta() -> None:
    """Task A (circle) and task B (converge) plus u_β with x_d = the task centre (CDC Fig. 3, docs/paper.md §4)."""
    a, b = PAPER.ball("A"), PAPER.ball("B")
    obstacles = list(PAPER.obstacles)
    # circle from A's guard radius on the side facing O9 (the circle passes 0.132 from O9 and O10)
    x_a = np.array([0.6, -0.8]) * a.radius * (1 - 1e-3)
    field = Sum(CircleTask.at(a.center, x_a, 2.0), paper_repel("A"))
    sol = solve_ivp(field, (0, 3), x_a, rtol=1e-8, atol=1e-10, max_step=0.05)
    assert np.all(np.linalg.norm(sol.y.T - a.center, axis=-1) <= a.radius)
    # converge from B's boundary at the entry angles that collide without u_β (about 91° and 230°)
    rep_b = Repel.around(b.center, [PAPER.ball(k) for k in obstacles], mode_delta(PAPER, obstacles, "B"))
    for deg in (92.0, 231.0):
        x_b = np.array(b.center) + b.radius * (1 - 1e-3) * np.array(
            [math.cos(math.radians(deg)), math.sin(math.radians(deg))]
        )
        assert rep_b.clearance(x_b) > 0  # B overlaps O1 and O2, but not at these angles
        bare = solve_ivp(ConvergeTask(np.array(b.center), 0.9428090415820634), (0, 3), x_b, max_step=0.05)
        assert rep_b.clearance(bare.y.T).min() < 0  # the literal eq. (34) collides with O1 (docs/paper.md §4)
        field = Sum(ConvergeTask(np.array(b.center), 0.9428090415820634), rep_b)
        sol = solve_ivp(field, (0, 3), x_b, rtol=1e-8, atol=1e-10, max_step=0.05, dense_output=True)
        xs = sol.sol(np.linspace(0, 3, 3001)).T
        assert rep_b.clearance(xs).min() > 0
        assert np.all(np.linalg.norm(xs - b.center, axis=-1) <= b.radius)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_single_state_fast_path_equals_the_vectorised_field(n):
    """Repel's and Attract's one-state hot paths compute the same field as the batch code."""
    from mitlnav.control.fields import Attract, PhaseParameters

    rng = np.random.default_rng(n)
    worst = 0.0
    for _ in range(150):
        goal = rng.normal(size=n) * 3
        balls = [Ball(tuple(rng.normal(size=n) * 4), float(rng.uniform(0.3, 2))) for _ in range(5)]
        field_ = Repel.around(goal, balls, float(rng.uniform(0.05, 1.5)))
        for _ in range(10):
            b = balls[rng.integers(5)]
            c = np.array(b.center)
            if rng.random() < 0.3:  # on or near a ray M_i, where the ⊥ term and the band act
                ray = (c - goal) / np.linalg.norm(c - goal)
                x = c + ray * (b.radius + rng.uniform(0, 0.5)) + rng.normal(size=n) * 1e-6
            else:
                x = c + rng.normal(size=n) * b.radius * 1.3
            batch = field_(0.0, x[None, :])[0]
            single = field_(0.0, x)
            worst = max(worst, float(np.max(np.abs(batch - single)) / max(1.0, np.max(np.abs(batch)))))
    assert worst < 1e-7
    params = PhaseParameters(50.0, 0.01, 0.7, 1.0)
    a = Attract(np.zeros(n), params, t0=1.0)
    xs = rng.normal(size=(20, n)) * 3
    for x in xs:
        np.testing.assert_allclose(a(2.5, x), a(2.5, x[None, :])[0], rtol=1e-13, atol=1e-13)


def _near_surfaces(rng: np.random.Generator, balls: list[Ball], size: int) -> np.ndarray:
    """Random 2-D points in the δ-shells of ``balls`` (up to 0.5 off their surfaces), where u_β acts."""
    pick = rng.integers(len(balls), size=size)
    c = np.array([balls[j].center for j in pick])
    r = np.array([balls[j].radius for j in pick])
    ang = rng.uniform(0.0, 2.0 * np.pi, size)
    return c + (r + rng.uniform(0.0, 0.5, size))[:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)


def test_the_fast_paths_equal_the_reference_to_1e_12():
    """One numpy arithmetic per controller is the reference (:func:`repel_pairs`, :class:`Attract` on a
    batch of states); each fast path — the reference engine's plain-float one-state path and the batch
    engine's compiled kernel — computes the same field to 1e-12 (relative) on random points."""
    from mitlnav import api
    from mitlnav.control.batch import _Engine

    rng = np.random.default_rng(12)
    goal = np.array(PAPER.ball("A").center)
    balls = [PAPER.ball(o) for o in PAPER.obstacles]
    rep = Repel.around(goal, balls, 0.4)
    xs = _near_surfaces(rng, balls, 400)
    reference = np.sum(rep.per_obstacle(xs), axis=-2)
    fast = np.array([rep(0.0, x) for x in xs])
    scale = np.maximum(1.0, np.abs(reference))
    assert np.max(np.abs(fast - reference) / scale) < 1e-12
    att = Attract(
        goal, phase_parameters(np.array([-4.0, 11.0]), PAPER.ball("A"), 3.9, k=1.0, margin=0.01), 0.5
    )
    ref_att = att(2.0, xs)
    assert (
        np.max(np.abs(np.array([att(2.0, x) for x in xs]) - ref_att) / np.maximum(1.0, np.abs(ref_att)))
        < 1e-12
    )

    p = api.plan(api.spec_of_world(PAPER), PAPER)
    starts = rng.uniform(-10.0, 10.0, (60, 2))
    eng = _Engine(p.automaton, PAPER, starts, 28.0, True)
    eng.enter_all()  # every start in reach:A with its own phase
    idx = np.arange(starts.shape[0])
    for x in (_near_surfaces(rng, balls, 60), rng.uniform(-12.0, 12.0, (60, 2))):
        t = rng.uniform(0.0, 3.0, 60)
        compiled, numpy_ = eng.field(idx, t, x), eng.field_numpy(idx, t, x)
        assert np.max(np.abs(compiled - numpy_) / np.maximum(1.0, np.abs(numpy_))) < 1e-12


def test_task_laws_single_state_paths_equal_the_batch_code():
    from mitlnav.control.fields import CircleTask, ConvergeTask

    rng = np.random.default_rng(7)
    for direction in ("clockwise", "counterclockwise"):
        task = CircleTask.at([1.0, -2.0], [1.6, -1.5], 2.0, direction)
        for x in rng.normal(size=(50, 2)) * 2 + [1.0, -2.0]:
            np.testing.assert_allclose(task(0.0, x), task(0.0, x[None, :])[0], rtol=1e-12, atol=1e-12)
    conv = ConvergeTask(np.array([3.0, 4.0]), 0.94)
    for x in [*(rng.normal(size=(50, 2)) + [3.0, 4.0]), np.array([3.0, 4.0]), np.array([3.0 + 1e-6, 4.0])]:
        np.testing.assert_allclose(conv(0.0, x), conv(0.0, x[None, :])[0], rtol=1e-12, atol=1e-15)
