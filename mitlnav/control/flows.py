"""The vocabulary every engine reports a run in, and the geometry of a mode's goal.

Responsibility: how a run ended (:data:`Outcome`), one stay in a mode (:class:`ModeRun`), the radius
a reach guard fires at and u_γ aims at (:func:`guard_radius`), and the heading a unicycle starts
with (:func:`initial_heading`). The rules of the modes are :mod:`mitlnav.control.modes`'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.world.inflate import aim_radius
from mitlnav.world.model import Ball, World

#: A leg's u_γ aims 0.1 % inside the via-point's ball, so that its arrive guard fires before ρ's end.
VIA_DEPTH = 1e-3

__all__ = ["Outcome", "ModeRun", "guard_radius", "initial_heading", "VIA_DEPTH"]


Outcome = Literal["done", "violated", "stalled", "failed"]
"""How a run ended: ``done`` (the plan completed), ``violated`` (a deadline expired, a collision, the
workspace or the funnel was left), ``stalled`` (a watchdog fired) or ``failed`` (the batch engine's
integrator or evaluation budget gave out); both engines report it."""


@dataclass(frozen=True, slots=True)
class ModeRun:
    """One stay in a mode: ``[start, end]``, the event it emitted on leaving (τᵢ) and why it left."""

    name: str
    start: float
    end: float
    event: str | None = None
    exit: str = ""


Array = NDArray[np.float64]


def guard_radius(world: World, region: str | None, ball: Ball) -> float:
    """The radius a reach guard fires at and u_γ aims at: a region's r − margin (− ℓ,
    :func:`~mitlnav.world.inflate.aim_radius`), or 0.1 % inside a point goal's ball."""
    if region is not None:
        return aim_radius(world, region)
    return ball.radius * (1.0 - VIA_DEPTH)


def initial_heading(h: HybridAutomaton, world: World, start: ArrayLike | None = None) -> float:
    """A unicycle starts facing the goal of the first mode from ``start`` (default ``world.start``);
    the +x axis when there is no goal or the start is its centre."""
    goal = h.mode(h.initial).flow.goal
    if goal is None:
        return 0.0
    p = np.asarray(world.start if start is None else start, dtype=float)[:2]
    d = np.asarray(world.ball(goal).center, dtype=float)[:2] - p
    return math.atan2(float(d[1]), float(d[0])) if float(np.hypot(d[0], d[1])) > 0.0 else 0.0
