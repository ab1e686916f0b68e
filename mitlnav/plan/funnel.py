"""The performance function ρ(t) of a reach leg — u_γ's funnel — and when the robot gets through it.

Responsibility: ``distance, aim ball, time left, speed limit → PhaseParameters`` (eqs. 6–9 and
their speed-limited form, docs/numerics.md §4 and docs/design.md §4), and the arrival time
those parameters give the robot (:func:`approach_time`). The funnel is part of the plan: the
preflight walks the legs with the same parameters the simulator computes at each switch, and the
controllers (:mod:`mitlnav.control.fields`) follow it. Floats and small numpy arrays; no scipy.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.plan.travel import FUNNEL_SPEED_SHARE, FUNNEL_XI_STARTS, funnel_speed
from mitlnav.world.model import Ball, Phase

__all__ = ["PhaseParameters", "phase_parameters", "check_phase", "approach_time", "XI_MAX"]

Array = NDArray[np.float64]

#: ξ is clipped here before ε = −log1p(−ξ): ε(XI_MAX) ≈ 27.6 keeps u_γ finite outside the funnel.
XI_MAX = 1.0 - 1e-12


def _as_points(x: ArrayLike) -> Array:
    return np.asarray(x, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class PhaseParameters:
    """Parameters of the performance function ρ(t) (eq. 6, or its speed-limited form) and of u_γ (eq. 15).

    The paper's ρ(t) = (ρ0 − ρ∞)e^{−lt} + ρ∞ (eq. 6) when ``v = 0``. With ``v > 0`` (a leg the
    exponential funnel cannot fly under ``max_speed``, :func:`phase_parameters`) the funnel's radius
    √ρ first shrinks *linearly* at speed v, √ρ(t) = √ρ0 − v·t for t ≤ ``t1``, and then decays as
    eq. (6) from ρ1 = ρ(t1) with l = 2v√ρ1/(ρ1 − ρ∞), so that ρ and α = −ρ̇/ρ (eq. 14) are
    continuous at t1. Prop. 2 needs only ρ > 0 and α bounded: ξ̇ = −2kε(ξ)ξ holds for any such ρ.

    ``centre`` and ``gamma0`` (γ(x₀) = ‖x₀ − x_d‖², eq. 5) record where the phase started, for
    :func:`controller_bound`; ``warnings`` lists violations of eqs. (7)–(9) found when an
    override was checked, or that the speed limit could not be kept (empty when all is well).
    """

    rho0: float
    rho_inf: float
    l: float  # noqa: E741 - the paper's symbol
    k: float
    centre: tuple[float, ...] | None = None
    gamma0: float | None = None
    warnings: tuple[str, ...] = ()
    v: float = 0.0
    t1: float = 0.0

    @property
    def rho1(self) -> float:
        """ρ where the exponential part (eq. 6) starts: ρ0, or (√ρ0 − v·t1)² after the linear part."""
        if self.t1 <= 0.0:
            return self.rho0
        root = math.sqrt(self.rho0) - self.v * self.t1
        return root * root

    def rho(self, s: ArrayLike) -> NDArray[np.float64]:
        """ρ at time ``s`` since the mode started (eq. 6, after the linear part when ``t1 > 0``)."""
        s = np.asarray(s, dtype=np.float64)
        if self.t1 <= 0.0:
            return (self.rho0 - self.rho_inf) * np.exp(-self.l * s) + self.rho_inf
        root = math.sqrt(self.rho0) - self.v * np.minimum(s, self.t1)
        tail = (self.rho1 - self.rho_inf) * np.exp(-self.l * np.maximum(s - self.t1, 0.0)) + self.rho_inf
        return np.where(s < self.t1, root * root, tail)

    def alpha(self, s: ArrayLike) -> NDArray[np.float64]:
        """α = −ρ̇/ρ at time ``s`` since the mode started (eq. 14)."""
        s = np.asarray(s, dtype=np.float64)
        if self.t1 <= 0.0:
            decay = (self.rho0 - self.rho_inf) * np.exp(-self.l * s)
            return self.l * decay / (decay + self.rho_inf)
        root = math.sqrt(self.rho0) - self.v * np.minimum(s, self.t1)
        decay = (self.rho1 - self.rho_inf) * np.exp(-self.l * np.maximum(s - self.t1, 0.0))
        return np.where(s < self.t1, 2.0 * self.v / root, self.l * decay / (decay + self.rho_inf))

    def gain_terms(self, s: float) -> tuple[float, float]:
        """(ρ, α/2) at one time ``s`` since the mode started, in floats (u_γ's hot path, eq. 15)."""
        if s < self.t1:
            root = math.sqrt(self.rho0) - self.v * s
            return root * root, self.v / root
        decay = (self.rho1 - self.rho_inf) * math.exp(-self.l * (s - self.t1))
        rho = decay + self.rho_inf
        if rho < _RHO_FLOOR:  # ρ∞ = 0 and the decay underflowed: ρ at the least normal float (ξ is
            return _RHO_FLOOR, 0.5 * self.l  # then clipped) and α = l·decay/ρ at its limit l
        return rho, 0.5 * self.l * (decay / rho)

    def entry_bound(self, radius: float) -> float:
        """The time at which ρ(t) = radius², so ‖x − x_d‖ < radius from then on (eqs. 6, 9)."""
        if radius**2 <= self.rho_inf:
            return math.inf
        if radius**2 >= self.rho0:
            return 0.0
        if self.t1 > 0.0 and radius**2 >= self.rho1:
            return (math.sqrt(self.rho0) - radius) / self.v
        return self.t1 + math.log((self.rho1 - self.rho_inf) / (radius**2 - self.rho_inf)) / self.l


def check_phase(
    params: PhaseParameters | Phase, x_start: ArrayLike, ball: Ball, time_left: float
) -> list[str]:
    """Violations of eqs. (7)–(9) for a phase that starts at ``x_start`` with ``time_left`` to go.

    (7) ρ0 > γ(x₀), (8) ρ∞ < r², (9) l ≥ (1/τ)·ln((ρ0 − ρ∞)/(r² − ρ∞)), with r the region's radius
    (the paper's condition for entering the ball by τ). Returns plain strings, empty when all hold.
    """
    x0 = _as_points(x_start)
    gamma0 = float(np.sum((x0 - np.asarray(ball.center)) ** 2))
    r2 = ball.radius**2
    out: list[str] = []
    if not params.rho0 > gamma0:
        out.append(
            f"eq. (7) fails: rho0 = {params.rho0:g} ≤ γ(x₀) = ‖x₀ − x_d‖² = {gamma0:.6g}: "
            "the start is outside the funnel"
        )
    if not params.rho_inf < r2:
        out.append(f"eq. (8) fails: rho_inf = {params.rho_inf:g} ≥ r² = {r2:.6g}")
    elif params.rho0 > params.rho_inf:
        needed = math.log(max(params.rho0 - params.rho_inf, 1e-300) / (r2 - params.rho_inf)) / time_left
        if params.l < needed:
            out.append(
                f"eq. (9) fails: l = {params.l:g} < (1/τ)·ln((ρ0 − ρ∞)/(r² − ρ∞)) = {needed:.6g} "
                f"for τ = {time_left:.6g}: entry by the deadline is not guaranteed"
            )
    return out


def phase_parameters(
    x_start: ArrayLike,
    ball: Ball,
    time_left: float,
    *,
    k: float,
    margin: float,
    override: Phase | None = None,
    max_speed: float | None = None,
    xi0: float = 0.5,
    kappa: float = 1.0,
    c_inf: float = 1e-2,
    slack: float = 1e-2,
) -> PhaseParameters:
    """u_γ's parameters for a reach of ``ball`` by ``time_left`` from ``x_start`` (eqs. 7–9).

    Computed at the switch, from the time left (docs/numerics.md §4), aiming at
    ``r′ = r(1 − margin)`` so that the guard (fired at r′) keeps positive robustness:

    * ρ0 = max(γ₀/ξ0, (1 + κ)r′²), so ξ(0) ≤ ξ0 = 0.5 keeps the barrier far from stiffness (eq. 7);
    * ρ∞ = c·r′² (eq. 8);
    * l = (1 + s)·(1/τ)·ln((ρ0 − ρ∞)/(r′² − ρ∞)) (eq. 9 with slack s).

    With ``max_speed`` ū, when the nominal peak (k·ε0 + α0/2)·√γ0 of u_γ (:func:`nominal_peak`; ξ, ε
    and α√ρ only decrease along the run, Prop. 2) of these parameters exceeds ū, the leg gets the
    speed-limited funnel instead (:func:`_speed_limited_phase`): √ρ shrinks linearly at a speed v < ū
    chosen from the time left, then decays as eq. (6); k is lowered so that the peak stays ≤ ū. When
    even that funnel needs v ≥ ū, its parameters come back with a warning (the simulator saturates
    the field and the deadline is not guaranteed; the preflight refuses such legs).

    An ``override`` (the CDC paper's values) is used as given and checked against (7)–(9) for the
    actual start and time left with the region's radius r; violations go to ``warnings``.
    Note that (9) with r (the paper's condition) can hold with equality, as the CDC value l = 0.8
    does for τ = 7, while ρ then reaches the guard radius r′² a little after τ.

    Raises
    ------
    ValueError
        If ``time_left ≤ 0`` (the deadline has passed: the schedule is infeasible), or ``k ≤ 0``.
    """
    if not time_left > 0.0:
        raise ValueError(
            f"time_left = {time_left:g} ≤ 0: the deadline for reaching the ball at {tuple(ball.center)} "
            "has already passed, so no u_γ can meet it (eq. 9 needs τ > 0)"
        )
    if not k > 0.0:
        raise ValueError(f"k = {k:g}: the gain of u_γ must be positive (eq. 15)")
    x0 = _as_points(x_start)
    centre = tuple(float(c) for c in ball.center)
    gamma0 = float(np.sum((x0 - np.asarray(centre)) ** 2))
    if override is not None:
        warnings = check_phase(override, x0, ball, time_left)
        return PhaseParameters(
            float(override.rho0),
            float(override.rho_inf),
            float(override.l),
            float(k),
            centre,
            gamma0,
            tuple(warnings),
        )
    r2 = (ball.radius * (1.0 - margin)) ** 2

    def phase(xi: float, gain: float) -> tuple[PhaseParameters, float, float]:
        """Parameters for ξ(0) ≤ xi, and the two parts of the nominal peak (eq. 15 at t = 0)."""
        rho0 = max(gamma0 / xi, (1.0 + kappa) * r2)
        rho_inf = c_inf * r2
        lam = (1.0 + slack) * math.log((rho0 - rho_inf) / (r2 - rho_inf)) / time_left
        eps0 = -math.log1p(-min(gamma0 / rho0, XI_MAX))
        root = math.sqrt(gamma0)
        return (
            PhaseParameters(rho0, rho_inf, lam, float(gain), centre, gamma0),
            eps0 * root,
            0.5 * lam * (rho0 - rho_inf) / rho0 * root,
        )

    params, eps_part, alpha_part = phase(xi0, k)
    if max_speed is None or k * eps_part + alpha_part <= max_speed:
        return params
    return _speed_limited_phase(gamma0, r2, time_left, k, max_speed, centre, xi0, kappa, c_inf, slack)


def _speed_limited_phase(
    gamma0: float,
    r2: float,
    time_left: float,
    k: float,
    max_speed: float,
    centre: tuple[float, ...],
    xi0: float,
    kappa: float,
    c_inf: float,
    slack: float,
) -> PhaseParameters:
    """The funnel for a leg whose exponential ρ (eq. 6) would ask u_γ for more than ``max_speed`` ū.

    The exponential funnel shrinks fastest at the start, where the robot is farthest: its α√ρ/2 is
    about l·√ρ0/2 there, ln(ρ0/r²)/2 times the average speed the leg needs, and once the field is
    saturated the robot falls out of it. Here the funnel's radius shrinks *linearly* at a speed v
    (:class:`PhaseParameters`; ρ0 from eq. 7 with ξ(0) = ξ, then eq. 6 from the aim radius on),
    v = (1 + s)(√ρ0 − r)/τ (:func:`~mitlnav.plan.travel.funnel_speed`, the analogue of eq. 9), and
    the funnel is invariant under the radial saturation ‖u‖ ≤ ū as long as v < ū: near ξ = 1, ε(ξ)
    makes u_γ dominate, the saturated robot approaches x_d at ū, and ξ̇ ≤ 2ξ(v − ū)/√ρ < 0 (u_β only
    adds a non-positive part, property 2 of eq. 29). k is kept: where the field is saturated the
    robot runs ahead of the funnel at the limit, and it then follows it (ξ only decreases) into the
    aim ball by t1 = τ/(1 + s). With v ≥ ū the funnel still holds the robot as long as it reaches the aim ball
    by t1 at ū (‖x − x_d‖ − ū·t < √ρ0 − v·t, both sides linear in t). The deepest ξ(0) of
    :data:`~mitlnav.plan.travel.FUNNEL_XI_STARTS` whose v is at most
    :data:`~mitlnav.plan.travel.FUNNEL_SPEED_SHARE`·ū is taken, else the shallowest. (A funnel that
    shrinks at the share itself, entering well before τ, was tried: the robot then flies saturated
    for longer, and where u_β chatters at a trap, RK45's stages overshoot the limit.) When the robot
    cannot get there by t1 even at ū, the parameters come back with a warning (the preflight refuses
    such legs before the run, :func:`~mitlnav.plan.feasibility.refuse_funnel_speed`).
    """
    r = math.sqrt(r2)
    rho_inf = c_inf * r2
    starts = tuple(x for x in FUNNEL_XI_STARTS if x >= xi0) or (xi0,)
    rho0, v = math.inf, math.inf
    for xi in starts:
        rho0 = max(gamma0 / xi, (1.0 + kappa) * r2)
        v = funnel_speed(math.sqrt(rho0), r, time_left, 1.0, slack)
        if v <= FUNNEL_SPEED_SHARE * max_speed:
            break

    t1 = (math.sqrt(rho0) - r) / v
    lam = 2.0 * v * r / (r2 - rho_inf)
    warnings: tuple[str, ...] = ()
    if v >= max_speed and math.sqrt(gamma0) - r >= max_speed * t1:
        warnings = (
            f"u_γ's speed-limited funnel reaches the aim radius {r:.4g} by t1 = {t1:.4g} s, and the robot, "
            f"{math.sqrt(gamma0):.4g} from the goal's centre, cannot get there by then at the saturated "
            f"speed {max_speed:.4g}: the deadline is not guaranteed",
        )
    return PhaseParameters(rho0, rho_inf, lam, float(k), centre, gamma0, warnings, v, t1)


#: The least ρ the one-time gain terms return (:meth:`PhaseParameters.gain_terms`): with ρ∞ = 0 the
#: decay of eq. (6) underflows to 0, and ξ = ‖e‖²/ρ must stay a number (clipped to XI_MAX).
_RHO_FLOOR = sys.float_info.min


def approach_time(
    params: PhaseParameters, distance: float, radius: float, speed: float, horizon: float
) -> float:
    """When the robot, ``distance`` from x_d at the switch, is predicted to be within ``radius`` of it.

    The radial model of u_γ (eq. 15) under the saturation ‖u‖ ≤ ū = ``speed``:
    ḋ = −min(ū, (k·ε(d²/ρ) + α/2)·d), ε(ξ) = −ln(1 − ξ) with ξ clipped to :data:`XI_MAX`, ρ and α
    from ``params`` (eq. 6 or its speed-limited form). Far from x_d the robot runs at ū; close in it
    slows as u_γ does — ξ̇ = −2kε(ξ)ξ (Prop. 2), so ξ falls only like 1/t once it is small — which
    is why a leg takes longer than its length at ū, most of all a leg into a small ball (a
    via-point). u_β and the path's bends are left out: a ``distance`` larger than the true one
    (the length of the way around the sets avoided) stands in for them. Fourth-order Runge–Kutta,
    each step moving d by at most 2 %, the entry located by linear interpolation in the last step.

    Returns ``math.inf`` when the model is not inside ``radius`` by ``horizon`` (seconds since the
    switch). A single run of the paper's unicycle robot matches the simulator to 1 ms per leg.
    """
    if distance <= radius:
        return 0.0
    if not (horizon > 0.0 and speed > 0.0):
        return math.inf
    k = params.k

    def rate(s: float, d: float) -> float:
        rho, half_alpha = params.gain_terms(s)
        xi = min(d * d / rho, XI_MAX)
        return -min(speed, (k * -math.log1p(-xi) + half_alpha) * d)

    t, d = 0.0, distance
    h_max = horizon / 64.0
    while t < horizon:
        f0 = rate(t, d)
        h = min(h_max, 0.02 * d / max(-f0, 1e-300), horizon - t)
        k2 = rate(t + 0.5 * h, d + 0.5 * h * f0)
        k3 = rate(t + 0.5 * h, d + 0.5 * h * k2)
        k4 = rate(t + h, d + h * k3)
        d_next = d + h * (f0 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        if d_next <= radius:
            return t + h * (d - radius) / (d - d_next)
        t, d = t + h, d_next
    return math.inf
