"""Robot models: how a vector field u(t, p) drives the robot's state, with its input limits.

Responsibility: ``Robot (world file) → Kinematics``: the state layout, the closed loop
``ṡ = F(t, s)`` for a field, the body centre (what the checker sees) and the controlled point (what
the field acts on). Input: a :data:`~mitlnav.control.fields.Field` and a disturbance w(t); output:
right-hand sides for the integrator.

* :class:`SingleIntegrator` — ẋ = sat(u(t, x)) + w(t), any dimension; the controlled point is x.
* :class:`Unicycle` — a differential-drive robot, s = (x, y, θ), ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω.
  The point p = (x, y) + ℓ(cos θ, sin θ) ahead of the axle follows the field through the
  near-identity diffeomorphism: ṗ = R(θ)·diag(1, ℓ)·(v, ω), so (v, ω) = (u·h, u·h⊥/ℓ) with h the
  heading, gives ṗ = u exactly while the limits are not active. |v| ≤ max_speed, |ω| ≤ max_turn_rate:
  where ω would exceed the turn-rate limit, v and ω are scaled down together (the robot slows to
  turn), so ṗ = κ·u, 0 < κ < 1, keeps the field's direction. Clipping ω alone let a fast robot
  run straight on while the field turned, and its point entered grown obstacles.

sat is the radial saturation u·min(1, ū/‖u‖): it keeps the field's direction (so u_β still pushes
away from the sets, and u_γ still points into the funnel), but the funnel's rate (and so the deadline)
is no longer guaranteed while it acts.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.control.fields import Field
from mitlnav.plan.travel import SPEED_HEADROOM
from mitlnav.world.model import Robot

__all__ = ["Kinematics", "SingleIntegrator", "Unicycle", "kinematics", "saturate", "SPEED_HEADROOM"]

Array = NDArray[np.float64]

Signal = Callable[[float], Array]


def saturate(u: Array, limit: float | None) -> Array:
    """u·min(1, limit/‖u‖) along the last axis (radial saturation); ``None`` leaves u as it is."""
    if limit is None:
        return u
    if u.ndim == 1:
        norm1 = math.sqrt(float(u @ u))
        return u * (limit / norm1) if norm1 > limit else u
    norm = np.linalg.norm(u, axis=-1, keepdims=True)
    return u * np.minimum(1.0, limit / np.where(norm > 0.0, norm, 1.0))


@dataclass(frozen=True, slots=True)
class SingleIntegrator:
    """ẋ = sat(u(t, x)) + w(t) (the paper's model, eq. 3), with an optional speed limit."""

    n: int
    max_speed: float | None = None

    @property
    def state_size(self) -> int:
        return self.n

    def initial(self, position: ArrayLike, heading: float | None = None) -> Array:
        return np.array(position, dtype=float)

    def centre(self, s: Array) -> Array:
        return s

    def point(self, s: Array) -> Array:
        return s

    def heading(self, s: Array) -> Array | None:
        return None

    def closed_loop(self, f: Field, w: Signal | None) -> Field:
        limit = None if self.max_speed is None else SPEED_HEADROOM * self.max_speed
        if limit is None and w is None:
            return f
        if w is None:

            def rhs(t: float, s: Array) -> Array:
                return saturate(f(t, s), limit)

            return rhs

        def rhs_w(t: float, s: Array) -> Array:
            return saturate(f(t, s), limit) + w(t)

        return rhs_w

    def commanded(self, f: Field, t: Array, s: Array) -> Array:
        """The unsaturated field at the samples (for reporting where saturation acted)."""
        return np.array([f(float(ti), si) for ti, si in zip(t, s, strict=True)])

    def drive_rows(self, s: Array, u: Array) -> Array:
        """ṡ for many states at once: rows ``s`` (k, n) with the field ``u`` (k, n) at their controlled
        points, without the disturbance — the law of :meth:`closed_loop`, row by row (the batch engine's)."""
        return saturate(u, None if self.max_speed is None else SPEED_HEADROOM * self.max_speed)


@dataclass(frozen=True, slots=True)
class Unicycle:
    """A planar differential-drive robot, s = (x, y, θ); the point ℓ ahead of the axle follows the field."""

    lookahead: float
    max_speed: float | None = None
    max_turn_rate: float | None = None

    @property
    def state_size(self) -> int:
        return 3

    def initial(self, position: ArrayLike, heading: float | None = None) -> Array:
        p = np.asarray(position, dtype=float)
        if p.shape == (3,):
            return p.copy()
        return np.array([p[0], p[1], 0.0 if heading is None else heading])

    def centre(self, s: Array) -> Array:
        return s[..., :2]

    def point(self, s: Array) -> Array:
        theta = s[..., 2]
        return s[..., :2] + self.lookahead * np.stack([np.cos(theta), np.sin(theta)], axis=-1)

    def heading(self, s: Array) -> Array | None:
        return s[..., 2]

    def closed_loop(self, f: Field, w: Signal | None) -> Field:
        ell, om_max = self.lookahead, self.max_turn_rate
        v_max = None if self.max_speed is None else SPEED_HEADROOM * self.max_speed

        def rhs(t: float, s: Array) -> Array:
            c, st = math.cos(s[2]), math.sin(s[2])
            p = np.array((s[0] + ell * c, s[1] + ell * st))
            u = saturate(f(t, p), v_max)
            v = float(u[0]) * c + float(u[1]) * st
            om = (-float(u[0]) * st + float(u[1]) * c) / ell
            if om_max is not None and abs(om) > om_max:
                scale = om_max / abs(om)  # slow down to turn: ṗ = scale·u keeps the field's direction
                v, om = v * scale, om * scale
            out = np.array((v * c, v * st, om))
            if w is not None:
                out[:2] += w(t)
            return out

        return rhs

    def commanded(self, f: Field, t: Array, s: Array) -> Array:
        p = self.point(s)
        return np.array([f(float(ti), pi) for ti, pi in zip(t, p, strict=True)])

    def drive_rows(self, s: Array, u: Array) -> Array:
        """ṡ = (v cos θ, v sin θ, ω) for many states at once: rows ``s`` (k, 3) with the field ``u``
        (k, 2) at their points ℓ ahead, without the disturbance — the law of :meth:`closed_loop`, row by
        row (the batch engine's): u saturated, v = u·h, ω = u·h⊥/ℓ, both scaled down together where |ω| would
        exceed max_turn_rate."""
        c, st = np.cos(s[:, 2]), np.sin(s[:, 2])
        u = saturate(u, None if self.max_speed is None else SPEED_HEADROOM * self.max_speed)
        v = u[:, 0] * c + u[:, 1] * st
        om = (-u[:, 0] * st + u[:, 1] * c) / self.lookahead
        if self.max_turn_rate is not None:
            scale = np.minimum(1.0, self.max_turn_rate / np.maximum(np.abs(om), 1e-300))
            v, om = v * scale, om * scale
        return np.stack([v * c, v * st, om], axis=1)


Kinematics = SingleIntegrator | Unicycle


def kinematics(robot: Robot, n: int) -> Kinematics:
    """The model of a world's ``robot:`` section in dimension ``n``."""
    if robot.is_unicycle:
        return Unicycle(robot.lookahead, robot.max_speed, robot.max_turn_rate)
    return SingleIntegrator(n, robot.max_speed)
