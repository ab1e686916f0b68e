"""Controllers: the paper's time-dependent vector fields as broadcasting numpy callables.

Responsibility: the velocity fields of paper Section III and V — the prescribed-performance
attractor u_γ (eq. 15), the obstacle field u_β (eqs. 29–32), the task laws of Section V
(circle, finite-time convergence, hold) and their sum (eq. 31). u_γ follows the funnel whose
parameters (eqs. 7–9) :mod:`mitlnav.plan.funnel` chooses at a mode switch (docs/numerics.md §4). Input: geometry (centres,
radii, :class:`mitlnav.world.model.Ball`) and parameters; output: frozen callables ``f(t, x) -> u``
with ``x`` of shape ``(..., n)`` and ``u`` of the same shape, broadcasting over the leading axes.

No field ever returns NaN or inf. Where the paper's formulas leave their domain (ξ ≥ 1 in
eq. 11, dᵢ ≤ 0 in eq. 29, x = x_d) the fields use a finite extension and expose the quantity
(:meth:`Attract.xi`, :meth:`Repel.clearance`) so that the simulator can stop on a terminal
event instead.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.plan.funnel import XI_MAX, PhaseParameters, check_phase, phase_parameters
from mitlnav.world.model import CIRCLE_RADIAL_GAIN, Ball, Circle, Converge, Direction, Hold, Phase, Task

__all__ = [
    "Field",
    "PhaseParameters",
    "phase_parameters",
    "check_phase",
    "controller_bound",
    "nominal_peak",
    "Attract",
    "Repel",
    "CircleTask",
    "ConvergeTask",
    "HoldTask",
    "Sum",
    "task_field",
    "fixed_normal",
    "XI_MAX",
    "PhaseArrays",
    "phase_parameters_batch",
    "attract_batch",
    "attract_xi_batch",
    "circle_plane_batch",
    "circle_batch",
    "converge_batch",
    "repel_pairs",
]

Array = NDArray[np.float64]
Field = Callable[[float, Array], Array]

# dᵢ is floored at _D_FLOOR·rᵢ² inside eq. (29): a clearance of about 5e-13·rᵢ, well below the
# 1e-10 closest approaches of the literal field near a ray Mᵢ (docs/numerics.md §6), so the floor never acts in a
# run that stays in free space, and inside an obstacle the push stays finite.
_D_FLOOR = 1e-12


def _as_points(x: ArrayLike) -> Array:
    return np.asarray(x, dtype=np.float64)


def _rot90(v: Array) -> Array:
    """The +90° rotation ``[-v₂, v₁]`` of 2-D vectors, shape (..., 2)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def fixed_normal(direction: ArrayLike) -> Array:
    """A unit vector normal to ``direction`` (shape (n,), n ≥ 2), fixed and deterministic.

    In 2-D the +90° rotation of the unit direction; in n > 2 Gram–Schmidt of the standard basis
    vector along the smallest ``|component|`` of ``direction`` (docs/numerics.md §5,
    "the perpendicular"). A zero direction gives the first basis vector orthogonal to e₁, i.e. e₂.
    """
    w = _as_points(direction)
    norm = float(np.linalg.norm(w))
    n = w.shape[-1]
    if norm == 0.0:
        out = np.zeros(n)
        out[1] = 1.0
        return out
    w = w / norm
    if n == 2:
        return _rot90(w)
    basis = np.zeros(n)
    basis[int(np.argmin(np.abs(w)))] = 1.0
    v = basis - (basis @ w) * w
    return v / np.linalg.norm(v)


# ---------------------------------------------------------------------------------------------------
# Parameters of u_γ (eqs. 7–9)


def nominal_peak(params: PhaseParameters) -> float:
    """The bound (k·ε0 + α0/2)·√γ0 on ‖u_γ‖ along the whole phase (eq. 15 at t = 0).

    Along the closed loop ξ is non-increasing (ξ̇/ξ = −2kε(ξ) plus u_β's part, which is ≤ 0 by
    property 2 of eq. 29), and α√ρ decreases, so ‖u_γ‖ = (kε(ξ) + α/2)√(ξρ) never exceeds its value at
    the start. Tighter than :func:`controller_bound` by √ξ0.
    """
    if params.gamma0 is None:
        raise ValueError("nominal_peak needs γ(x₀) (params.gamma0 is not set)")
    eps0 = -math.log1p(-min(params.gamma0 / params.rho0, XI_MAX))
    alpha0 = float(params.alpha(0.0))
    return (params.k * eps0 + alpha0 / 2.0) * math.sqrt(params.gamma0)


def controller_bound(params: PhaseParameters, x0: ArrayLike, centre: ArrayLike | None = None) -> float:
    """The tight a-priori bound (kε₀ + ᾱ/2)·√ρ0 on ‖u_γ‖ along the run (docs/numerics.md §4).

    ε₀ = ε(γ(x₀)/ρ0) and ᾱ = α(0) = l(ρ0 − ρ∞)/ρ0. Tighter than the paper's (23), which has ᾱ
    where ᾱ/2 suffices; it bounds u_γ only, never u_γ + u_β (u_β has no a-priori bound).
    ``centre`` defaults to ``params.centre``.
    """
    c = params.centre if centre is None else centre
    if c is None:
        raise ValueError("controller_bound needs the goal centre (params.centre is not set)")
    gamma0 = float(np.sum((_as_points(x0) - _as_points(c)) ** 2))
    xi0 = min(gamma0 / params.rho0, XI_MAX)
    eps0 = -math.log1p(-xi0)
    alpha0 = float(params.alpha(0.0))
    return (params.k * eps0 + alpha0 / 2.0) * math.sqrt(params.rho0)


# ---------------------------------------------------------------------------------------------------
# u_γ (eq. 15)


@dataclass(frozen=True, slots=True, eq=False)
class Attract:
    """Prescribed-performance attraction to ``centre`` (paper eq. 15).

    u_γ(t, x) = −(k·ε(ξ) + α(t)/2)(x − x_d), ξ = ‖x − x_d‖²/ρ(t − t0), ε = −log1p(−ξ), α = −ρ̇/ρ,
    with ρ measured from the mode's start ``t0``. For ξ ≥ 1 (outside the funnel, which the exact
    closed loop never reaches, Prop. 2) ξ is clipped to :data:`XI_MAX`: a finite field that keeps
    pointing at x_d. The simulator watches :meth:`xi` for the terminal "funnel left" event.

    One arithmetic, :func:`_u_gamma` (numpy, broadcasting), is the reference, shared with the batch
    engine's :func:`attract_batch`; one 2-D state at one time, the integrator's usual call, takes the
    same formula in plain floats (the one fast path of the reference engine, as :class:`Repel`'s; the
    batch engine's compiled kernel is the other transcription, :mod:`mitlnav.control.kernels`;
    ``tests/test_controllers.py`` holds both to the reference).

    Parameters
    ----------
    centre : ndarray, shape (n,)
    params : PhaseParameters
    t0 : float, the mode's start time (s)
    """

    centre: Array
    params: PhaseParameters
    t0: float = 0.0

    _c0: float = field(init=False, repr=False, default=0.0)
    _c1: float = field(init=False, repr=False, default=0.0)

    def __post_init__(self) -> None:
        centre = _as_points(self.centre).copy()
        object.__setattr__(self, "centre", centre)
        if centre.shape == (2,):
            object.__setattr__(self, "_c0", float(centre[0]))
            object.__setattr__(self, "_c1", float(centre[1]))

    def xi(self, t: float, x: ArrayLike) -> Array:
        """ξ(t, x) = γ(x)/ρ(t) (eq. 10); shape (...,). Unclipped, so ξ ≥ 1 is visible."""
        e = _as_points(x) - self.centre
        result: Array = np.sum(e * e, axis=-1) / self.params.rho(t - self.t0)
        return result

    def gain(self, t: float, ee: float) -> tuple[float, float]:
        """(g, ρ) at time ``t`` for a point at squared distance ``ee`` from x_d, in floats: u_γ = −g·e
        (eq. 15, g = k·ε(ξ) + α/2, ξ clipped as :meth:`__call__` clips it) and the funnel's ρ (eq. 6)."""
        rho, half_alpha = self.params.gain_terms(t - self.t0)
        xi1 = min(ee / rho, XI_MAX)
        return self.params.k * -math.log1p(-xi1) + half_alpha, rho

    def __call__(self, t: float, x: ArrayLike) -> Array:
        """Velocity at state(s) ``x`` of shape (..., n); returns the same shape."""
        s = t - self.t0
        p = self.params
        if isinstance(x, np.ndarray) and x.shape == (2,) and isinstance(s, float):  # one 2-D state
            e0, e1 = float(x[0]) - self._c0, float(x[1]) - self._c1
            if p.t1 > 0.0:
                rho, half_alpha = p.gain_terms(s)
            else:
                decay = (p.rho0 - p.rho_inf) * math.exp(-p.l * s)
                rho = decay + p.rho_inf
                half_alpha = 0.5 * p.l * decay / rho
            xi1 = min((e0 * e0 + e1 * e1) / rho, XI_MAX)
            g = -(p.k * -math.log1p(-xi1) + half_alpha)
            return np.array((g * e0, g * e1))
        return _u_gamma(_as_points(x) - self.centre, p.k, p.rho(s), 0.5 * p.alpha(s))


def _u_gamma(e: Array, k: float | Array, rho: ArrayLike, half_alpha: ArrayLike) -> Array:
    """u_γ = −(k·ε(ξ) + α/2)·e of eq. (15) with ξ = ‖e‖²/ρ clipped to :data:`XI_MAX`, ε = −log1p(−ξ);
    ``e = x − x_d`` of shape (..., n), ``k``, ``rho`` and ``half_alpha`` = α/2 broadcasting with (...)."""
    xi = np.minimum(np.sum(e * e, axis=-1) / rho, XI_MAX)
    gain = k * -np.log1p(-xi) + half_alpha
    result: Array = -gain[..., None] * e
    return result


# ---------------------------------------------------------------------------------------------------
# u_β (eqs. 25–32)


def _bump(s: Array) -> Array:
    """C¹ bump (1 − s²)² on |s| < 1, 0 outside; 1 at s = 0."""
    return np.where(np.abs(s) < 1.0, (1.0 - s * s) ** 2, 0.0)


def _segment(x: Array, goal: Array, centre: Array) -> tuple[Array, Array, Array, Array, Array, Array]:
    """e = x − x_d, q = x − pᵢ, ê, ‖e‖, λ (eq. 28) and ∇βᵢ (eq. 30) for broadcastable (..., n) arrays;
    λ, ‖e‖ of shape (...,)."""
    e = x - goal
    q = x - centre
    ee = np.sum(e * e, axis=-1)
    at_goal = ee == 0.0
    qe = np.sum(q * e, axis=-1)
    lam = np.clip(np.where(at_goal, 1.0, qe / np.where(at_goal, 1.0, ee)), 0.0, 1.0)  # λ = 1 at x = x_d
    lam_ = lam[..., None]
    grad = 2.0 * (1.0 - lam_) * (q - lam_ * e)  # eq. (30), all three cases
    # In the interior case ∇β ⊥ e analytically; remove the rounding residue along e so that
    # u_β·e ≤ 0 holds to rounding even where σ/d is huge.
    e_norm = np.sqrt(ee)
    e_hat = e / np.where(at_goal, 1.0, e_norm)[..., None]
    interior = (lam > 0.0) & (lam < 1.0)
    grad = grad - np.where(interior[..., None], np.sum(grad * e_hat, axis=-1)[..., None] * e_hat, 0.0)
    return e, q, e_hat, e_norm, lam, grad


def repel_pairs(
    x: Array,
    goal: Array,
    centre: Array,
    radius: Array,
    shell: Array,
    normal: Array,
    *,
    band: bool = True,
    band_angle: float = 0.2,
    ray_tol: float = 1e-9,
) -> Array:
    """The terms u_βᵢ of eq. (29) (see :class:`Repel`) for pairs (state, avoided ball): the reference.

    ``x``, the goal x_d, the centre pᵢ and the fixed normal nᵢ (:func:`fixed_normal`) are arrays of
    shape (..., n), ``radius`` rᵢ and ``shell`` δᵢ = δ(δ + 2rᵢ) of shape (...,), all broadcast against
    each other: one row per pair for the batch engine (starts in different modes have different
    goals and δ), or the states against the avoided sets for :meth:`Repel.per_obstacle`.
    """
    n = x.shape[-1]
    e, q, e_hat, e_norm, lam, grad = _segment(x, goal, centre)
    r2 = radius**2
    d = np.sum(q * q, axis=-1) - r2
    s = np.clip(d / shell, 0.0, 1.0)
    sigma = 2.0 * s**3 - 3.0 * s**2 + 1.0  # C¹ switch; 1 for d ≤ 0, 0 for d ≥ δᵢ
    gain = sigma / np.maximum(d, _D_FLOOR * r2)  # finite inside obstacles
    # ⊥ term on Mᵢ (angular tolerance) and, optionally, the widened band around it.
    w = centre - goal  # pᵢ − x_d
    w_norm = np.sqrt(np.sum(w * w, axis=-1))
    q_norm = np.sqrt(np.sum(q * q, axis=-1))
    denom = q_norm * w_norm
    cos = np.where(denom > 0.0, np.sum(q * w, axis=-1) / np.where(denom > 0.0, denom, 1.0), -1.0)
    on_ray = cos > 1.0 - ray_tol
    # The unit direction of (x − x_d)^⊥: exactly on Mᵢ (v = (I − êêᵀ)(x − pᵢ) at rounding level)
    # the fixed one — +90° rotation in 2-D, the projected nᵢ in n > 2 — and off it the side of
    # the ray that x is on, v̂. Choosing the side matters: inside the angular tolerance a fixed
    # sign pushes half of the cone back across the ray, and there it cancels the band exactly
    # (a start on M₃ of Table I then collided with O3).
    if n == 2:
        fixed = _rot90(e_hat)
    else:
        nrm = normal - np.sum(normal * e_hat, axis=-1)[..., None] * e_hat
        nrm_len = np.sqrt(np.sum(nrm * nrm, axis=-1))[..., None]
        fixed = np.where(nrm_len > 0.0, nrm / np.where(nrm_len > 0.0, nrm_len, 1.0), 0.0)
    v = q - np.sum(q * e_hat, axis=-1)[..., None] * e_hat
    v_len = np.sqrt(np.sum(v * v, axis=-1))
    # Below 1e-9·‖x − pᵢ‖, v is mostly cancellation error and its direction is meaningless.
    tiny = v_len <= 1e-9 * q_norm
    side = np.where(tiny[..., None], fixed, v / np.where(tiny, 1.0, v_len)[..., None])
    side = side - np.sum(side * e_hat, axis=-1)[..., None] * e_hat  # re-orthogonalise to ê
    side_len = np.sqrt(np.sum(side * side, axis=-1))[..., None]
    side = np.where(side_len > 0.0, side / np.where(side_len > 0.0, side_len, 1.0), 0.0)
    weight = np.where(on_ray, 1.0, 0.0)
    if band:
        angle = np.arccos(np.clip(cos, -1.0, 1.0))
        weight = weight + _bump(angle / band_angle)
    total = grad + (weight * e_norm)[..., None] * side
    # Every term satisfies u_βᵢ·(x − x_d) ≤ 0 exactly (property 2); drop a positive rounding
    # residue along ê, which the 1/dᵢ gain would otherwise amplify near the surfaces.
    along = np.sum(total * e_hat, axis=-1)
    total = total - np.maximum(along, 0.0)[..., None] * e_hat
    result: Array = gain[..., None] * total
    return result


@dataclass(frozen=True, slots=True, eq=False)
class Repel:
    """Obstacle field u_β = Σᵢ u_βᵢ over the avoided balls, all with one goal x_d (eqs. 29–32).

    u_βᵢ = σᵢ/dᵢ · (∇βᵢ + 1_{Mᵢ}(x)·(x − x_d)^⊥), with λ̃, λ = clip(λ̃, 0, 1) (eq. 28), ∇βᵢ of
    eq. (30) written as 2(1 − λ)(x − pᵢ − λ(x − x_d)) (which is all three cases), dᵢ = ‖x − pᵢ‖² − rᵢ²,
    δᵢ = δ(δ + 2rᵢ) and the C¹ switch σᵢ.

    * Mᵢ = {pᵢ + μ(pᵢ − x_d), μ > 0} is tested with an angular tolerance:
      cos∠(x − pᵢ, pᵢ − x_d) > 1 − ``ray_tol``.
    * (x − x_d)^⊥ = ‖x − x_d‖·ŝᵢ. Exactly on Mᵢ (where v = (I − êêᵀ)(x − pᵢ) vanishes to rounding)
      ŝᵢ is the +90° rotation of ê in 2-D, and in n > 2 the fixed unit normal nᵢ ⊥ (pᵢ − x_d) of
      :func:`fixed_normal`, precomputed per (obstacle, goal) and projected orthogonal to ê. Off
      the exact ray but inside the tolerance ŝᵢ = v̂ (the side x is on): a fixed sign would push
      half of the tolerance cone back across the ray. Either way ŝᵢ ⊥ (x − x_d), so
      u_β·(x − x_d) ≤ 0 holds to rounding everywhere (docs/numerics.md §5).
    * ``band`` (default **on**) adds the widened band of docs/numerics.md §5: inside the cone of
      half-angle θ = ``band_angle`` (0.2 rad) around Mᵢ, bump(angle/θ)·σᵢ/dᵢ·‖x − x_d‖·ŝᵢ. It is
      orthogonal to x − x_d (γ is untouched, so Prop. 2's funnel is kept) and (x − pᵢ)·v̂ ≥ 0 (dᵢ
      is not decreased). Without it, βᵢ → 0 near the ray and only the measure-zero ⊥ term repels,
      so the robot is pushed in until dᵢ ~ βᵢ; starts more than θ off every ray are unaffected (the
      paper's start [−4, 11] is 33° off). docs/numerics.md §5 gives the closest approaches
      measured with and without it.
    * Inside an obstacle (dᵢ ≤ 0) and at the surface the field stays finite: dᵢ is floored at
      1e-12·rᵢ², so the push is the paper's direction ((x − pᵢ)·∇βᵢ = 2(1 − λ)βᵢ ≥ 0) with a large
      finite magnitude. :meth:`clearance` lets the simulator stop on collision.
    * At x = x_d the field is 0 (the λ = 1 branch; βᵢ is undefined there, eq. 26).

    One arithmetic, :func:`repel_pairs` (numpy, broadcasting), is the reference; a single 2-D state,
    the integrator's usual call, takes a plain-float transcription of it (``_point2``, the one fast
    path of the reference engine; ``benchmarks/bench_simulate.py`` measures the gain and
    ``tests/test_controllers.py`` checks the two agree). The batch engine's compiled kernel
    (:mod:`mitlnav.control.kernels`) is the other transcription.

    Parameters
    ----------
    goal : ndarray, shape (n,)
    centres : ndarray, shape (m, n)
    radii : ndarray, shape (m,)
    delta : float, the shell width δ of eq. (29) (Prop. 5 wants 0 < δ < r̄)
    """

    goal: Array
    centres: Array
    radii: Array
    delta: float
    band: bool = True
    band_angle: float = 0.2
    ray_tol: float = 1e-9
    names: tuple[str, ...] = ()
    normals: Array = field(init=False)
    _shell: Array = field(init=False, repr=False)
    _goal_list: list[float] = field(init=False, repr=False)
    _centres_list: list[list[float]] = field(init=False, repr=False)
    _radii_list: list[float] = field(init=False, repr=False)
    _shell_list: list[float] = field(init=False, repr=False)
    _reach2_list: list[float] = field(init=False, repr=False)
    _w_list: list[list[float]] = field(init=False, repr=False)
    _w_norm_list: list[float] = field(init=False, repr=False)
    _outer_list: list[tuple[float, ...]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        goal = _as_points(self.goal).copy()
        centres = _as_points(self.centres).reshape(-1, goal.shape[-1]).copy()
        radii = _as_points(self.radii).reshape(-1).copy()
        if centres.shape[0] != radii.shape[0]:
            raise ValueError(f"{centres.shape[0]} centres but {radii.shape[0]} radii")
        if not self.delta > 0.0:
            raise ValueError(f"δ = {self.delta:g}: the shell width must be positive (eq. 29)")
        normals = np.array([fixed_normal(p - goal) for p in centres]).reshape(centres.shape)
        object.__setattr__(self, "goal", goal)
        object.__setattr__(self, "centres", centres)
        object.__setattr__(self, "radii", radii)
        object.__setattr__(self, "normals", normals)
        shell = self.delta * (self.delta + 2.0 * radii)  # δᵢ of eq. (29)
        object.__setattr__(self, "_shell", shell)
        # plain-float copies for the single 2-D state path (:meth:`_point2`)
        w = centres - goal
        object.__setattr__(self, "_goal_list", goal.tolist())
        object.__setattr__(self, "_centres_list", centres.tolist())
        object.__setattr__(self, "_radii_list", radii.tolist())
        object.__setattr__(self, "_shell_list", shell.tolist())
        object.__setattr__(self, "_reach2_list", (radii**2 + shell).tolist())  # ‖x − pᵢ‖² < rᵢ² + δᵢ
        object.__setattr__(self, "_w_list", w.tolist())
        object.__setattr__(self, "_w_norm_list", np.linalg.norm(w, axis=-1).tolist())
        outer = np.sqrt(radii**2 + shell)  # the δ-shells' outer radii
        object.__setattr__(
            self, "_outer_list", [(*c, o) for c, o in zip(centres.tolist(), outer.tolist(), strict=True)]
        )

    @classmethod
    def around(
        cls,
        goal: ArrayLike,
        balls: Sequence[Ball],
        delta: float,
        *,
        band: bool = True,
        band_angle: float = 0.2,
        names: Sequence[str] = (),
    ) -> Repel:
        """u_β for the avoided ``balls`` with goal ``goal`` (eq. 32)."""
        n = _as_points(goal).shape[-1]
        centres = np.array([b.center for b in balls], dtype=np.float64).reshape(-1, n)
        radii = np.array([b.radius for b in balls], dtype=np.float64)
        return cls(
            _as_points(goal), centres, radii, delta, band=band, band_angle=band_angle, names=tuple(names)
        )

    def clearance(self, x: ArrayLike) -> Array:
        """minᵢ (‖x − pᵢ‖ − rᵢ), shape (...,); +inf when nothing is avoided. ≤ 0 means a collision."""
        x = _as_points(x)
        if self.radii.size == 0:
            return np.full(x.shape[:-1], np.inf)
        if x.shape == (2,):  # one 2-D state: in plain floats
            x0, x1 = float(x[0]), float(x[1])
            return np.array(
                min(
                    math.hypot(x0 - p0, x1 - p1) - r
                    for (p0, p1), r in zip(self._centres_list, self._radii_list, strict=True)
                )
            )
        dist = np.linalg.norm(x[..., None, :] - self.centres, axis=-1)
        result: Array = np.min(dist - self.radii, axis=-1)
        return result

    def shell_gap(self, x: ArrayLike) -> float:
        """How far one state ``x`` is outside every δ-shell: minᵢ (‖x − pᵢ‖ − √(rᵢ² + δᵢ)) (eq. 29); u_β
        is zero where it is positive. +inf when nothing is avoided."""
        xa = _as_points(x)
        if self.radii.size == 0:
            return math.inf
        if xa.shape == (2,):
            x0, x1 = float(xa[0]), float(xa[1])
            best = math.inf
            for p0, p1, outer in self._outer_list:
                v = math.hypot(x0 - p0, x1 - p1) - outer
                if v < best:
                    best = v
            return best
        return float(
            np.min(np.linalg.norm(xa - self.centres, axis=-1) - np.sqrt(self.radii**2 + self._shell))
        )

    def _rows(
        self, x: Array, near: NDArray[np.intp] | None = None
    ) -> tuple[Array, Array, Array, Array, Array, Array]:
        """x, x_d, pᵢ, rᵢ, δᵢ, nᵢ broadcast against each other: (..., m, n) and (..., m) (all sets, or
        the sets ``near`` for one state)."""
        if near is None:
            return x[..., None, :], self.goal, self.centres, self.radii, self._shell, self.normals
        return x, self.goal, self.centres[near], self.radii[near], self._shell[near], self.normals[near]

    def beta(self, x: ArrayLike) -> Array:
        """βᵢ(x) = ‖yᵢ − pᵢ‖², yᵢ = x − λᵢ(x − x_d) the closest point of [x, x_d] (eqs. 26–28); (..., m)."""
        xs, goal, centres, *_ = self._rows(_as_points(x))
        e, q, _, _, lam, _ = _segment(xs, goal, centres)
        y_minus_p = q - lam[..., None] * e
        result: Array = np.sum(y_minus_p * y_minus_p, axis=-1)
        return result

    def grad_beta(self, x: ArrayLike) -> Array:
        """∇βᵢ(x) of eq. (30), shape (..., m, n)."""
        xs, goal, centres, *_ = self._rows(_as_points(x))
        return _segment(xs, goal, centres)[-1]

    def per_obstacle(self, x: ArrayLike) -> Array:
        """The terms u_βᵢ, shape (..., m, n) (eq. 29)."""
        x = _as_points(x)
        m, n = self.centres.shape
        if m == 0:
            return np.zeros((*x.shape[:-1], 0, n))
        return repel_pairs(*self._rows(x), band=self.band, band_angle=self.band_angle, ray_tol=self.ray_tol)

    def __call__(self, t: float, x: ArrayLike) -> Array:
        """u_β at state(s) ``x`` of shape (..., n); returns the same shape (eq. 32)."""
        x = _as_points(x)
        if x.shape == (2,) and self.radii.size:
            # One 2-D state: only the sets whose δ-shell holds x contribute (σᵢ = 0 outside it; on the
            # shell's edge too, so ‖x − pᵢ‖² < rᵢ² + δᵢ in plain floats picks the same terms)
            x0, x1 = float(x[0]), float(x[1])
            near2 = [
                i
                for i, ((p0, p1), reach2) in enumerate(
                    zip(self._centres_list, self._reach2_list, strict=True)
                )
                if (x0 - p0) * (x0 - p0) + (x1 - p1) * (x1 - p1) < reach2
            ]
            if not near2:
                return np.zeros(2)
            return np.array(self._point2(x0, x1, near2))
        if x.ndim == 1 and self.radii.size:
            # One state: only the sets whose δ-shell holds x contribute (σᵢ = 0 outside it).
            q = x - self.centres
            d = np.einsum("ij,ij->i", q, q) - self.radii**2
            near = np.flatnonzero(d < self._shell)
            if near.size == 0:
                return np.zeros_like(x)
            if x.shape[0] == 2:
                return np.array(self._point2(float(x[0]), float(x[1]), near.tolist()))
            terms = repel_pairs(
                *self._rows(x, near), band=self.band, band_angle=self.band_angle, ray_tol=self.ray_tol
            )
            single: Array = np.sum(terms, axis=0)
            return single
        result: Array = np.sum(self.per_obstacle(x), axis=-2)
        return result

    def _point2(self, x0: float, x1: float, near: list[int]) -> tuple[float, float]:
        """:func:`repel_pairs` summed over the sets ``near`` for one 2-D state, in plain floats, term by term.

        The integrator's hot path: numpy's per-call overhead on arrays of two numbers is most of the
        cost of a right-hand side, so the same arithmetic is written out without it.
        """
        g0, g1 = self._goal_list
        e0, e1 = x0 - g0, x1 - g1
        ee = e0 * e0 + e1 * e1
        at_goal = ee == 0.0
        e_norm = math.sqrt(ee)
        h0, h1 = (e0, e1) if at_goal else (e0 / e_norm, e1 / e_norm)
        f0, f1 = -h1, h0  # the +90° rotation of ê: the fixed ⊥ direction exactly on Mᵢ
        out0 = out1 = 0.0
        for i in near:
            p0, p1 = self._centres_list[i]
            r = self._radii_list[i]
            q0, q1 = x0 - p0, x1 - p1
            lam = 1.0 if at_goal else min(max((q0 * e0 + q1 * e1) / ee, 0.0), 1.0)  # eq. (28)
            c = 2.0 * (1.0 - lam)
            a0, a1 = c * (q0 - lam * e0), c * (q1 - lam * e1)  # eq. (30)
            if 0.0 < lam < 1.0:
                ge = a0 * h0 + a1 * h1
                a0, a1 = a0 - ge * h0, a1 - ge * h1
            r2 = r * r
            qq = q0 * q0 + q1 * q1
            d = qq - r2
            sv = min(max(d / self._shell_list[i], 0.0), 1.0)
            gain = (2.0 * sv**3 - 3.0 * sv**2 + 1.0) / max(d, _D_FLOOR * r2)
            w0, w1 = self._w_list[i]
            q_norm = math.sqrt(qq)
            denom = q_norm * self._w_norm_list[i]
            cos = (q0 * w0 + q1 * w1) / denom if denom > 0.0 else -1.0
            qe = q0 * h0 + q1 * h1
            v0, v1 = q0 - qe * h0, q1 - qe * h1
            v_len = math.sqrt(v0 * v0 + v1 * v1)
            s0, s1 = (f0, f1) if v_len <= 1e-9 * q_norm else (v0 / v_len, v1 / v_len)
            se = s0 * h0 + s1 * h1
            s0, s1 = s0 - se * h0, s1 - se * h1
            s_len = math.sqrt(s0 * s0 + s1 * s1)
            s0, s1 = (s0 / s_len, s1 / s_len) if s_len > 0.0 else (0.0, 0.0)
            weight = 1.0 if cos > 1.0 - self.ray_tol else 0.0
            if self.band:
                b = math.acos(min(max(cos, -1.0), 1.0)) / self.band_angle
                if abs(b) < 1.0:
                    weight += (1.0 - b * b) ** 2
            t0, t1 = a0 + weight * e_norm * s0, a1 + weight * e_norm * s1
            along = t0 * h0 + t1 * h1
            if along > 0.0:
                t0, t1 = t0 - along * h0, t1 - along * h1
            out0 += gain * t0
            out1 += gain * t1
        return out0, out1


# ---------------------------------------------------------------------------------------------------
# Task laws (Section V)


@dataclass(frozen=True, slots=True, eq=False)
class CircleTask:
    """Circle ``centre`` at the activation distance d_a with constant ``speed`` (Section V, task A).

    In 2-D, clockwise: u = speed·[[0, 1], [−1, 0]](x − x_a)/‖x − x_a‖, as in the paper (the
    transpose for counterclockwise). A radial correction −``k_radial``(‖x − x_a‖ − d_a)ê holds the
    radius against drift (the integrator's, and the inward pull of u_β added in the task mode).
    In n > 2 the robot circles in the plane spanned by u₁ = (x(τ) − x_a)/d_a and a fixed unit normal
    u₂ ⊥ u₁ (:func:`fixed_normal`); the out-of-plane part is corrected with the same gain. Use
    :meth:`at` to build it at activation.

    Parameters
    ----------
    centre : ndarray, shape (n,)
    radius : float, d_a = ‖x(τ) − x_a‖
    u1, u2 : ndarray, shape (n,), the orthonormal plane of the circle
    """

    centre: Array
    radius: float
    u1: Array
    u2: Array
    speed: float = 2.0
    clockwise: bool = True
    k_radial: float = CIRCLE_RADIAL_GAIN

    @classmethod
    def at(
        cls,
        centre: ArrayLike,
        x_activation: ArrayLike,
        speed: float,
        direction: Direction = "clockwise",
        max_radius: float | None = None,
    ) -> CircleTask:
        """The circle task activated at ``x_activation`` (d_a is the distance then).

        ``max_radius`` caps the circle's radius: under a disturbance ‖w‖ ≤ d the radial error obeys
        ė = −k_radial·e + w_r, so it stays within d/k_radial of the circle, and a circle run at
        r − margin − d/k_radial keeps the robot ``margin`` inside the region.
        """
        c = _as_points(centre).copy()
        offset = _as_points(x_activation) - c
        d_a = float(np.linalg.norm(offset))
        n = c.shape[-1]
        if d_a > 0.0:
            u1 = offset / d_a
        else:
            u1 = np.zeros(n)
            u1[0] = 1.0
        u2 = fixed_normal(u1)
        if direction not in ("clockwise", "counterclockwise"):
            raise ValueError(f"direction must be clockwise or counterclockwise, got {direction!r}")
        radius = d_a if max_radius is None else min(d_a, max_radius)
        return cls(c, radius, u1, u2, float(speed), direction == "clockwise")

    def __call__(self, t: float, x: ArrayLike) -> Array:
        """Velocity at state(s) ``x`` of shape (..., n); returns the same shape."""
        if isinstance(x, np.ndarray) and x.shape == (2,):  # one 2-D state: the same law in floats
            c0, c1 = self.centre.tolist()
            e0, e1 = float(x[0]) - c0, float(x[1]) - c1
            (u10, u11), (u20, u21) = self.u1.tolist(), self.u2.tolist()
            a, b = e0 * u10 + e1 * u11, e0 * u20 + e1 * u21
            p0, p1 = a * u10 + b * u20, a * u11 + b * u21
            k = self.k_radial
            o0, o1 = -k * (e0 - p0), -k * (e1 - p1)
            rho = math.hypot(a, b)
            if rho == 0.0:
                return np.array((o0, o1))
            sign = self.speed * (1.0 if self.clockwise else -1.0) / rho
            rad = -k * (rho - self.radius) / rho
            return np.array(
                (sign * (b * u10 - a * u20) + rad * p0 + o0, sign * (b * u11 - a * u21) + rad * p1 + o1)
            )
        e = _as_points(x) - self.centre
        a = e @ self.u1
        b = e @ self.u2
        in_plane = a[..., None] * self.u1 + b[..., None] * self.u2
        dist: Array = np.hypot(a, b)
        safe = np.where(dist > 0.0, dist, 1.0)
        # clockwise in the (u₁, u₂) frame is (a, b) ↦ (b, −a); in 2-D u₂ = rot90(u₁), so this is the
        # paper's [[0, 1], [−1, 0]]·e.
        sign = 1.0 if self.clockwise else -1.0
        tangent = sign * (b[..., None] * self.u1 - a[..., None] * self.u2) / safe[..., None]
        radial = -self.k_radial * ((dist - self.radius) / safe)[..., None] * in_plane
        out_of_plane = -self.k_radial * (e - in_plane)
        u = self.speed * tangent + radial + out_of_plane
        return np.where((dist > 0.0)[..., None], u, out_of_plane)


@dataclass(frozen=True, slots=True, eq=False)
class ConvergeTask:
    """Finite-time convergence to ``centre``: u = −k_b √‖e‖ ê (Section V, task B).

    From distance d it arrives in 2√d/k_b (so the paper's k_b = (2/3)√2 takes 3 s from ‖e‖ = 2).
    The law is continuous but not Lipschitz at e = 0 (docs/numerics.md §7): its Jacobian grows like
    k_b/(2√‖e‖), so after arrival an explicit integrator chatters around the centre with ever
    smaller steps. Inside the tiny ball ‖e‖ < ``core`` (default 0.1 mm) it is continued by the
    linear law −k_b e/√core, which is Lipschitz (rate k_b/√core) and agrees on the sphere
    ‖e‖ = core: the robot reaches the core in finite time, as in the paper, and then converges
    exponentially. The ball of the region is held either way (Assumption 4).
    """

    centre: Array
    gain: float = 0.9428090415820634
    core: float = 1e-4

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _as_points(self.centre).copy())

    def __call__(self, t: float, x: ArrayLike) -> Array:
        """Velocity at state(s) ``x`` of shape (..., n); returns the same shape."""
        if isinstance(x, np.ndarray) and x.shape == (2,):  # one 2-D state: the same law in floats
            e0, e1 = float(x[0]) - float(self.centre[0]), float(x[1]) - float(self.centre[1])
            g = -self.gain / math.sqrt(max(math.hypot(e0, e1), self.core))
            return np.array((g * e0, g * e1))
        e = _as_points(x) - self.centre
        norm = np.linalg.norm(e, axis=-1)
        # −k √‖e‖ ê = −k e/√‖e‖ outside the core, −k e/√core inside it
        scale = self.gain / np.sqrt(np.maximum(norm, self.core))
        result: Array = -scale[..., None] * e
        return result


@dataclass(frozen=True, slots=True)
class HoldTask:
    """Stay: u = 0 (plus the obstacle field in the task mode)."""

    def __call__(self, t: float, x: ArrayLike) -> Array:
        """Zero velocity, same shape as ``x``."""
        return np.zeros_like(_as_points(x))


# ---------------------------------------------------------------------------------------------------
# Composition (eq. 31)


@dataclass(frozen=True, slots=True, eq=False)
class Sum:
    """The sum of vector fields, u = u_γ + u_β (eq. 31) or task + u_β (CDC Fig. 3)."""

    fields: tuple[Field, ...]

    def __init__(self, *fields: Field) -> None:
        flat: list[Field] = []
        for f in fields:
            flat.extend(f.fields if isinstance(f, Sum) else (f,))
        object.__setattr__(self, "fields", tuple(flat))

    def __call__(self, t: float, x: ArrayLike) -> Array:
        """Σ fᵢ(t, x), shape of ``x``."""
        x = _as_points(x)
        out = self.fields[0](t, x) if self.fields else np.zeros_like(x)
        for f in self.fields[1:]:
            out = out + f(t, x)
        return out


def task_field(
    task: Task | None,
    centre: ArrayLike,
    x_activation: ArrayLike,
    *,
    disturbance: float = 0.0,
    aim: float = math.inf,
) -> Field:
    """The Section V task law for a region's task, built at activation (``None`` holds position).

    With a disturbance bound ``disturbance`` > 0 a circle runs at most at ``aim − disturbance/k_radial``
    (:meth:`CircleTask.at`), ``aim`` being the radius the robot must stay within.
    """
    match task:
        case Circle(speed=speed, direction=direction):
            cap = aim - disturbance / CIRCLE_RADIAL_GAIN if disturbance > 0.0 else None
            return CircleTask.at(centre, x_activation, speed, direction, max_radius=cap)
        case Converge(gain=gain):
            return ConvergeTask(_as_points(centre), gain)
        case Hold() | None:
            return HoldTask()
    raise TypeError(f"unknown task {task!r}")  # pragma: no cover


# ---------------------------------------------------------------------------------------------------
# Batch variants: many starts at once, each with its own phase (the batch engine, control/batch.py)


@dataclass(frozen=True, slots=True)
class PhaseArrays:
    """:class:`PhaseParameters` for many starts at once: ρ0, ρ∞, l of shape (N,) and the gain k, one
    for all or per start (eqs. 6–9), and under a speed limit the speed-limited funnel's ``v``, ``t1`` per
    start (:class:`PhaseParameters`; zero: eq. 6)."""

    rho0: Array
    rho_inf: Array
    l: Array  # noqa: E741 - the paper's symbol
    k: float | Array
    v: Array | None = None  # the speed-limited funnel's shrink speed and end of its linear part
    t1: Array | None = None  # (PhaseParameters.v, .t1); None: the exponential funnel of eq. 6 for all

    def rho_half_alpha(self, s: Array) -> tuple[Array, Array]:
        """(ρ, α/2) at times ``s`` since each start's mode began: :meth:`PhaseParameters.gain_terms`
        (eq. 6, or the speed-limited funnel where ``t1 > 0``) start by start."""
        if self.t1 is None or self.v is None or not np.any(self.t1 > 0.0):
            decay = (self.rho0 - self.rho_inf) * np.exp(-self.l * s)
            rho = decay + self.rho_inf
            return rho, 0.5 * self.l * decay / rho
        lin = s < self.t1
        root = np.sqrt(self.rho0) - self.v * np.where(lin, s, self.t1)
        base = np.where(self.t1 > 0.0, root * root, self.rho0)
        # the exponential part from t1 on (0 inside the linear part, where its value is not used: no overflow)
        since = np.where(lin, 0.0, np.where(self.t1 > 0.0, s - self.t1, s))
        decay = (base - self.rho_inf) * np.exp(-self.l * since)
        rho_exp = decay + self.rho_inf
        safe = np.where(lin, root, 1.0)
        rho = np.where(lin, root * root, rho_exp)
        return rho, np.where(lin, self.v / safe, 0.5 * self.l * decay / rho_exp)


def phase_parameters_batch(
    x_start: Array,
    ball: Ball,
    time_left: Array,
    *,
    k: float,
    margin: float,
    override: Phase | None = None,
    xi0: float = 0.5,
    kappa: float = 1.0,
    c_inf: float = 1e-2,
    slack: float = 1e-2,
) -> PhaseArrays:
    """:func:`phase_parameters` for starts ``x_start`` of shape (N, n) with ``time_left`` of shape (N,).

    The same formulas (eqs. 7–9) element by element; an ``override`` is broadcast as given. The
    per-start checks of an override (``PhaseParameters.warnings``) are not made here.

    Raises
    ------
    ValueError
        If some ``time_left ≤ 0`` or ``k ≤ 0`` (as :func:`phase_parameters`).
    """
    tl = np.asarray(time_left, dtype=np.float64)
    if not np.all(tl > 0.0):
        raise ValueError(
            f"time_left = {float(np.min(tl)):g} ≤ 0: the deadline for reaching the ball at "
            f"{tuple(ball.center)} has already passed, so no u_γ can meet it (eq. 9 needs τ > 0)"
        )
    if not k > 0.0:
        raise ValueError(f"k = {k:g}: the gain of u_γ must be positive (eq. 15)")
    if override is not None:
        ones = np.ones(tl.shape)
        return PhaseArrays(
            float(override.rho0) * ones, float(override.rho_inf) * ones, float(override.l) * ones, float(k)
        )
    e = _as_points(x_start) - np.asarray(ball.center, dtype=np.float64)
    gamma0 = np.sum(e * e, axis=-1)
    r2 = (ball.radius * (1.0 - margin)) ** 2
    rho0 = np.maximum(gamma0 / xi0, (1.0 + kappa) * r2)
    rho_inf = np.full(tl.shape, c_inf * r2)
    lam = (1.0 + slack) * np.log((rho0 - rho_inf) / (r2 - rho_inf)) / tl
    return PhaseArrays(rho0, rho_inf, lam, float(k))


def attract_xi_batch(centre: Array, p: PhaseArrays, t0: Array, t: Array, x: Array) -> Array:
    """ξ = ‖x − x_d‖²/ρ(t − t0) (eq. 10) per start; ``t``, ``t0`` of shape (N,), ``x`` of shape (N, n)."""
    e = x - centre
    rho = p.rho_half_alpha(t - t0)[0]
    result: Array = np.sum(e * e, axis=-1) / rho
    return result


def attract_batch(centre: Array, p: PhaseArrays, t0: Array, t: Array, x: Array) -> Array:
    """u_γ of eq. (15) per start, each with its own phase (ρ0, ρ∞, l, t0): :class:`Attract`'s arithmetic."""
    rho, half_alpha = p.rho_half_alpha(t - t0)
    return _u_gamma(x - centre, p.k, rho, half_alpha)


def circle_plane_batch(centre: Array, x_activation: Array) -> tuple[Array, Array, Array]:
    """d_a, u₁, u₂ of :meth:`CircleTask.at` for many activations ``x_activation`` (N, n): (N,), (N, n), (N, n)."""
    offset = x_activation - centre
    d_a = np.linalg.norm(offset, axis=-1)
    n = centre.shape[-1]
    u1 = np.where((d_a > 0.0)[:, None], offset / np.where(d_a > 0.0, d_a, 1.0)[:, None], np.eye(n)[0])
    u2 = np.array([fixed_normal(u) for u in u1]).reshape(u1.shape)
    return d_a, u1, u2


def circle_batch(
    centre: Array,
    speed: Array,
    sign: Array,
    radius: Array,
    u1: Array,
    u2: Array,
    x: Array,
    k_radial: float = 1.0,
) -> Array:
    """The circle law of :class:`CircleTask` per start, each with its own centre, speed, direction
    (``sign`` +1 clockwise, −1 counterclockwise), plane (u₁, u₂) and radius d_a; shapes (N, n) / (N,)."""
    e = x - centre
    a = np.sum(e * u1, axis=-1)
    b = np.sum(e * u2, axis=-1)
    in_plane = a[:, None] * u1 + b[:, None] * u2
    rho = np.hypot(a, b)
    safe = np.where(rho > 0.0, rho, 1.0)
    tangent = sign[:, None] * (b[:, None] * u1 - a[:, None] * u2) / safe[:, None]
    radial = -k_radial * ((rho - radius) / safe)[:, None] * in_plane
    out_of_plane = -k_radial * (e - in_plane)
    u = speed[:, None] * tangent + radial + out_of_plane
    result: Array = np.where((rho > 0.0)[:, None], u, out_of_plane)
    return result


def converge_batch(centre: Array, gain: Array, x: Array, core: float = 1e-4) -> Array:
    """The finite-time law of :class:`ConvergeTask` per start (own centre and gain k_b)."""
    e = x - centre
    norm = np.sqrt(np.sum(e * e, axis=-1))
    result: Array = -(gain / np.sqrt(np.maximum(norm, core)))[:, None] * e
    return result
