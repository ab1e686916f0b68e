"""The robot's base between two control ticks: a held command, the base's response to it, and its motion.

Responsibility: ``state, base velocity, held command, dt → state, base velocity`` for the robots of
:mod:`mitlnav.control.robots`, as a sampled control loop drives them (docs/robot.md): the command
(a velocity vector for the single integrator, (v, ω) for the unicycle) is held between ticks; the
base tracks it through a first-order lag of time constant ``response_time`` with ‖acceleration‖ ≤
``max_accel`` (both optional: without them the base's velocity is the command); the disturbance
w(t) adds to the velocity. The sampled-data simulation integrates the true plant with it, and the
executor predicts with the same model (without the disturbance, which it cannot know). numpy only.

Integration: with no lag and no disturbance the single integrator moves exactly along the held
velocity, and the unicycle exactly along the arc of a held (v, ω); otherwise fixed substeps of
classical RK4 (at most :data:`SUBSTEP` seconds each) — the lag makes the velocity smooth within a
tick, the disturbance is smooth (:mod:`mitlnav.control.disturbance`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mitlnav.world.model import Robot

__all__ = ["Base", "SUBSTEP", "arc_step"]

Array = NDArray[np.float64]

#: The longest substep (s) of the plant's integration when it is not exact.
SUBSTEP = 2e-3


def arc_step(s: Array, v: float, om: float, dt: float) -> Array:
    """A unicycle state (x, y, θ) after ``dt`` at constant (v, ω): exactly along the arc."""
    x, y, th = float(s[0]), float(s[1]), float(s[2])
    if abs(om * dt) < 1e-9:
        mid = th + 0.5 * om * dt
        return np.array((x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), th + om * dt))
    r = v / om
    th1 = th + om * dt
    return np.array((x + r * (math.sin(th1) - math.sin(th)), y - r * (math.cos(th1) - math.cos(th)), th1))


@dataclass(frozen=True, slots=True)
class Base:
    """A robot's base as a sampled loop drives it: how it responds to a held command (see the module
    docstring). ``unicycle``: the state is (x, y, θ) and a command is (v, ω); else the state is the
    position and a command its velocity."""

    unicycle: bool
    response_time: float = 0.0
    max_accel: float | None = None

    @classmethod
    def of(cls, robot: Robot) -> Base:
        return cls(robot.is_unicycle, robot.response_time, robot.max_accel)

    @property
    def ideal(self) -> bool:
        """True when the base's velocity is the command at once (no lag, no acceleration limit)."""
        return self.response_time == 0.0 and self.max_accel is None

    def rate(self, command: Array, vel: Array) -> Array:
        """d(velocity)/dt: the first-order lag toward ``command``, its norm capped at ``max_accel``
        (for the unicycle the cap acts on v̇ alone; ω follows the lag)."""
        if self.response_time > 0.0:
            acc = (command - vel) / self.response_time
        else:  # no lag: as fast as the limit allows, here as a very fast lag the limit then caps
            acc = (command - vel) / SUBSTEP
        if self.max_accel is not None:
            if self.unicycle:
                acc = acc.copy()
                acc[0] = max(-self.max_accel, min(self.max_accel, float(acc[0])))
            else:
                norm = float(np.linalg.norm(acc))
                if norm > self.max_accel:
                    acc = acc * (self.max_accel / norm)
        return acc

    def advance(
        self,
        state: Array,
        vel: Array,
        command: Array,
        t: float,
        dt: float,
        disturbance: Callable[[float], Array] | None = None,
        samples: list[tuple[float, Array]] | None = None,
    ) -> tuple[Array, Array]:
        """The state and the base's velocity ``dt`` after ``t`` under the held ``command``; ``samples``
        (when given) collects (time, state) along the way for a trajectory."""
        if dt <= 0.0:
            return state.copy(), vel.copy()
        if self.ideal and disturbance is None:
            if self.unicycle:
                out = arc_step(state, float(command[0]), float(command[1]), dt)
                if samples is not None:
                    k = max(1, math.ceil(abs(float(command[1])) * dt / 0.05))  # arcs sampled every ~3°
                    for j in range(1, k):
                        samples.append(
                            (
                                t + dt * j / k,
                                arc_step(state, float(command[0]), float(command[1]), dt * j / k),
                            )
                        )
            else:
                out = state + command * dt
            if samples is not None:
                samples.append((t + dt, out.copy()))
            return out, command.copy()
        k = max(1, math.ceil(dt / SUBSTEP))
        h = dt / k
        s, v = state.copy(), vel.copy()

        def f(tt: float, ss: Array, vv: Array) -> tuple[Array, Array]:
            vb = command if self.ideal else vv
            if self.unicycle:
                ds = np.array((vb[0] * math.cos(ss[2]), vb[0] * math.sin(ss[2]), vb[1]))
            else:
                ds = vb.copy()
            if disturbance is not None:
                ds[: 2 if self.unicycle else ds.shape[0]] += disturbance(tt)
            dv = np.zeros_like(vv) if self.ideal else self.rate(command, vv)
            return ds, dv

        tt = t
        for _ in range(k):
            k1s, k1v = f(tt, s, v)
            k2s, k2v = f(tt + h / 2, s + h / 2 * k1s, v + h / 2 * k1v)
            k3s, k3v = f(tt + h / 2, s + h / 2 * k2s, v + h / 2 * k2v)
            k4s, k4v = f(tt + h, s + h * k3s, v + h * k3v)
            s = s + h / 6 * (k1s + 2 * k2s + 2 * k3s + k4s)
            v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            tt += h
            if samples is not None:
                samples.append((tt, s.copy()))
        if self.ideal:
            v = command.copy()
        return s, v
