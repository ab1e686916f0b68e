"""What a mode of the hybrid automaton does in a world: its vector field and its terminal events.

Responsibility: ``Mode, World, (t0, x0), τ's → ModeField`` — the flow of Def. 4 built at the
mode's entry, u_γ + Σu_β in reach modes (eq. 31) and u_ψ + Σu_β in task modes (CDC Fig. 3), with
u_γ's parameters chosen from eqs. (7)–(9) for the time left — and the small event objects that
end a mode (guard entered, collision, workspace left, funnel left), as zero-crossing functions
``g(t, x)`` with the ``terminal`` / ``direction`` attributes an ODE solver reads — and the record of one
stay in a mode (:class:`ModeRun`) that both engines report. No integrator here, so the batch engine
can reuse all of it without scipy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.control.fields import Attract, Field, Repel, Sum, phase_parameters, task_field
from mitlnav.control.robots import SPEED_HEADROOM
from mitlnav.plan.automaton import HybridAutomaton, Mode
from mitlnav.world.geometry import mode_delta, task_delta
from mitlnav.world.inflate import aim_radius, inflated
from mitlnav.world.model import Ball, World

#: A leg's u_γ aims 0.1 % inside the via-point's ball, so that its arrive guard fires before ρ's end.
_VIA_DEPTH = 1e-3

__all__ = [
    "Outcome",
    "ModeRun",
    "guard_radius",
    "ModeField",
    "mode_field",
    "ModeEvent",
    "EnterRegion",
    "Collision",
    "LeaveWorkspace",
    "LeaveFunnel",
    "initial_heading",
]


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


@dataclass(frozen=True, slots=True)
class ModeField:
    """The flow of one mode entered at (t0, x0): the composed field and its u_γ part (None outside reach).

    ``notes`` are violations of eqs. (7)–(9) found when a phase override was checked.
    """

    field: Field
    attract: Attract | None = None
    notes: tuple[str, ...] = ()


def guard_radius(world: World, region: str | None, ball: Ball) -> float:
    """The radius a reach guard fires at and u_γ aims at: a region's r − margin (− ℓ,
    :func:`~mitlnav.world.inflate.aim_radius`), or 0.1 % inside a point goal's ball."""
    if region is not None:
        return aim_radius(world, region)
    return ball.radius * (1.0 - _VIA_DEPTH)


def initial_heading(h: HybridAutomaton, world: World, start: ArrayLike | None = None) -> float:
    """A unicycle starts facing the goal of the first mode from ``start`` (default ``world.start``);
    the +x axis when there is no goal or the start is its centre."""
    goal = h.mode(h.initial).flow.goal
    if goal is None:
        return 0.0
    p = np.asarray(world.start if start is None else start, dtype=float)[:2]
    d = np.asarray(world.ball(goal).center, dtype=float)[:2] - p
    return math.atan2(float(d[1]), float(d[0])) if float(np.hypot(d[0], d[1])) > 0.0 else 0.0


def mode_field(
    mode: Mode, world: World, t0: float, x0: Array, events: Mapping[str, float], *, via_radius: float = 0.0
) -> ModeField:
    """The vector field of ``mode`` entered at time ``t0`` with the controlled point at ``x0``, given the τ's.

    Reach modes (and leave modes, whose goal is a point ball): u_γ (eq. 15) toward the goal's aim
    ball (radius r − margin, :func:`guard_radius`) with parameters from eqs. (7)–(9) for the
    deadline's time left (and the robot's speed limit), plus u_β (eqs. 29–32) of the mode's
    avoided sets grown by the body and the margin (:func:`~mitlnav.world.inflate.inflated`); task
    modes: the region's task law plus u_β with the task-mode δ (Assumption 4), on the same grown
    sets; wait modes (no goal): ẋ = 0. Legs of a guided reach (docs/guidance.md): u_γ to the
    via-point, a ball of the arrive guard's ``radius``, by the leg's share of the deadline, plus
    u_β with x_d the via-point; a flow's ``delta`` overrides the δ of eq. (29).

    Raises
    ------
    ValueError
        When the deadline has already passed (eq. 9 needs a positive time left).
    """
    fl = mode.flow
    goal: str | Ball | None = fl.goal if fl.point is None else fl.point.ball()
    grown = inflated(world)
    limit = None if world.robot.max_speed is None else SPEED_HEADROOM * world.robot.max_speed
    attract = None
    parts: list[Field] = []
    if fl.attract is not None or fl.point is not None:  # reach a region, or a point goal (leave)
        assert fl.deadline is not None
        ball = world.ball(fl.attract) if fl.attract is not None else fl.point.ball()  # type: ignore[union-attr]
        time_left = fl.deadline.resolve(dict(events)) - t0
        c = world.controller
        override = c.phases.get(fl.attract) if fl.attract is not None else None
        params = phase_parameters(
            x0,
            ball,
            time_left,
            k=c.k,
            margin=1.0 - guard_radius(world, fl.attract, ball) / ball.radius,
            override=override,
            max_speed=limit,
        )
        attract = Attract(np.asarray(ball.center, dtype=float), params, t0)
        parts.append(attract)
    elif mode.kind == "leg":
        assert fl.via is not None and fl.deadline is not None
        ball = Ball(fl.via, via_radius)
        c = world.controller
        params = phase_parameters(
            x0, ball, fl.leg_deadline(dict(events)) - t0, k=c.k, margin=_VIA_DEPTH, max_speed=limit
        )
        attract = Attract(np.asarray(fl.via, dtype=float), params, t0)
        parts.append(attract)
    elif mode.kind == "task":
        assert fl.task is not None
        region = world.regions[fl.task]
        w = world.simulation.disturbance
        parts.append(
            task_field(
                region.task,
                np.asarray(region.ball.center, dtype=float),
                x0,
                disturbance=w.bound if w is not None else 0.0,
                aim=aim_radius(world, fl.task),
            )
        )
    if fl.avoid and (goal is not None or fl.via is not None):
        if fl.via is not None:
            centre = np.asarray(fl.via, dtype=float)
        elif isinstance(goal, str):
            centre = np.asarray(world.ball(goal).center, dtype=float)
        else:
            assert goal is not None
            centre = np.asarray(goal.center, dtype=float)
        if fl.delta is not None:
            delta = fl.delta
        elif mode.kind == "task" and isinstance(goal, str):
            delta = task_delta(grown, fl.avoid, goal)[0]
        else:
            delta = mode_delta(grown, fl.avoid, goal)
        parts.append(
            Repel.around(
                centre, [grown.ball(n) for n in fl.avoid], delta, band=world.controller.band, names=fl.avoid
            )
        )
    notes = tuple(attract.params.warnings) if attract is not None else ()
    return ModeField(Sum(*parts), attract, notes)


# ---------------------------------------------------------------------------------------------------
# Terminal events: g(t, x) crosses zero in ``direction`` when the mode must end


@dataclass(frozen=True, slots=True, eq=False)
class ModeEvent:
    """A terminal zero-crossing event of a mode; ``name`` says which exit it is.

    ``on`` says which point of the robot ``x`` is: ``"point"`` (the controlled point the field acts
    on: the guard and the funnel) or ``"centre"`` (the body centre: collisions and the workspace).
    """

    terminal: ClassVar[bool] = True
    on: ClassVar[str] = "centre"
    direction: ClassVar[float] = -1.0
    name: ClassVar[str] = ""

    def __call__(self, t: float, x: Array) -> float:  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True, slots=True, eq=False)
class EnterRegion(ModeEvent):
    """The reach guard: ‖x − c‖ ≤ r_guard and t ≥ release (the ``not_before`` bounds); positive inside."""

    direction: ClassVar[float] = 1.0
    name: ClassVar[str] = "enter"
    on: ClassVar[str] = "point"
    centre: Array
    r_guard: float
    release: float = -math.inf

    def __call__(self, t: float, x: Array) -> float:
        return min(self.r_guard - float(np.linalg.norm(x - self.centre)), t - self.release)


@dataclass(frozen=True, slots=True, eq=False)
class Collision(ModeEvent):
    """The smallest clearance ‖x − pᵢ‖ − rᵢ to the mode's avoided sets (grown by the body radius); ≤ 0 is a
    collision of the body."""

    name: ClassVar[str] = "collision"
    centres: Array
    radii: Array

    def __call__(self, t: float, x: Array) -> float:
        return float(np.min(np.linalg.norm(x - self.centres, axis=1) - self.radii))


@dataclass(frozen=True, slots=True, eq=False)
class LeaveWorkspace(ModeEvent):
    """r_W − ‖x‖; ≤ 0 means the robot left the workspace ball."""

    name: ClassVar[str] = "workspace"
    radius: float

    def __call__(self, t: float, x: Array) -> float:
        return self.radius - float(np.linalg.norm(x))


@dataclass(frozen=True, slots=True, eq=False)
class LeaveFunnel(ModeEvent):
    """(1 − 1e-9) − ξ(t, x) for u_γ's funnel (eq. 10); ≤ 0 means the funnel was left (Prop. 2 broken)."""

    name: ClassVar[str] = "funnel"
    on: ClassVar[str] = "point"
    attract: Attract

    def __call__(self, t: float, x: Array) -> float:
        return (1.0 - 1e-9) - float(self.attract.xi(t, x))
