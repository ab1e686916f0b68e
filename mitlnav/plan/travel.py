"""Travel-time estimates of the plan's legs, and the standoff points of leave modes.

Responsibility: ``World, start, goal → seconds``. The least time of a leg is a lower bound:
the shortest collision-free distance between the two balls (around the obstacles and the sets
``avoided``, exact in 2-D by the tangent graph of :mod:`mitlnav.plan.route`; the straight-line
gap in n ≥ 3) at the robot's speed limit. The scheduler uses these bounds to refuse (or warn about)
deadlines no robot at that speed can meet, and the order search uses them as its bounds.

The speed limit is the world's ``robot.max_speed`` when the world gives one; otherwise
:data:`DEFAULT_MAX_SPEED`, and infeasible legs are then warnings, not errors.

Standoff points (leave modes, docs/design.md §5 and :mod:`mitlnav.plan.automaton`): a small ball
just outside the region being left, clear of every set avoided afterwards and inside the
workspace, on the side of the next goal when that side is free.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from mitlnav.world.inflate import aim_radius
from mitlnav.world.model import Ball, Converge, Hold, World

__all__ = [
    "DEFAULT_MAX_SPEED",
    "Speed",
    "Leg",
    "speed_limit",
    "leg_time",
    "leg_distance",
    "leg",
    "standoff",
    "leave_time",
    "SPEED_HEADROOM",
    "FUNNEL_SPEED_SHARE",
    "FUNNEL_XI_STARTS",
    "funnel_speed",
    "FUNNEL_SLACK",
    "flight_time",
    "holds_position",
    "after_task",
    "MIN_LEG",
]

DEFAULT_MAX_SPEED = 2.0
"""Speed limit (length units per second) assumed when the world gives none (``robot.max_speed``)."""


@dataclass(frozen=True, slots=True)
class Speed:
    """The robot's speed limit and whether the world states it (``explicit``) or it is the default."""

    value: float
    explicit: bool


@dataclass(frozen=True, slots=True)
class Leg:
    """One leg of the plan: from ``origin`` (a region name or ``"start"``) to ``goal``.

    ``distance`` is the least collision-free distance between the two balls (:func:`leg_distance`),
    ``time`` the least travel time at ``speed``.
    """

    origin: str
    goal: str
    distance: float
    time: float
    speed: float

    def describe(self, available: float) -> str:
        """``start → A: 7.25 away, 0.2 s available, needs 36.2/s (limit 2/s)``."""
        need = self.distance / available if available > 0 else math.inf
        return (
            f"{self.origin} → {self.goal}: {self.distance:.3g} away, {available:.3g} s available, "
            f"needs speed {need:.3g} (limit {self.speed:g})"
        )


def speed_limit(world: World | None) -> Speed:
    """The world's ``robot.max_speed`` (explicit), else :data:`DEFAULT_MAX_SPEED`."""
    robot = getattr(world, "robot", None) if world is not None else None
    value = getattr(robot, "max_speed", None)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0 and math.isfinite(value):
        return Speed(float(value), True)
    return Speed(DEFAULT_MAX_SPEED, False)


#: The field is saturated at this fraction of ``max_speed``: an RK45 step (one of its weights is
#: negative) and its dense-output interpolant can move a sample a few 1e-4 faster than the largest
#: field value they combine, and the trajectory's finite differences must stay within the limit.
SPEED_HEADROOM = 0.99

#: The speed-limited funnel's radius shrinks at most this fraction of the (saturated) speed limit
#: when the time allows: the rest is the robot's room to run ahead of the funnel, and to catch up
#: with it when u_β's detour slows its approach (docs/design.md §4).
FUNNEL_SPEED_SHARE = 0.8

#: ξ(0) = ‖x₀ − x_d‖²/ρ0 tried for the speed-limited funnel, deepest first; the last is the
#: closest to the funnel's edge a leg may start (eq. 7 with the least ρ0).
FUNNEL_XI_STARTS = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95)

#: eq. (9)'s slack s: a funnel reaches its aim radius by τ/(1 + s).
FUNNEL_SLACK = 1e-2


def funnel_speed(
    distance: float, radius: float, time_left: float, xi: float, slack: float = FUNNEL_SLACK
) -> float:
    """The speed v at which the speed-limited funnel's radius √ρ must shrink (docs/design.md §4) to
    come down from √ρ0 = ``distance``/√``xi`` (eq. 7 with ξ(0) = ``xi``) to the aim ``radius`` within
    ``time_left``/(1 + ``slack``) (eq. 9's slack): (1 + s)·(d/√ξ − r)/τ.
    """
    if not time_left > 0.0:
        return math.inf
    return (1.0 + slack) * max(distance / math.sqrt(xi) - radius, 0.0) / time_left


def _gap(a: Ball, b: Ball) -> float:
    return max(0.0, math.dist(a.center, b.center) - a.radius - b.radius)


def leg_time(world: World, start: Ball, goal: Ball, avoided: Sequence[str] = ()) -> float:
    """The least travel time from anywhere in ``start`` to ``goal`` (a lower bound).

    The shortest collision-free distance at the speed limit (:func:`leg_distance`).
    """
    return leg_distance(world, start, goal, avoided) / speed_limit(world).value


def leg_distance(world: World, start: Ball, goal: Ball, avoided: Sequence[str] = ()) -> float:
    """A lower bound on the length of any path from a point of ``start`` into ``goal`` that keeps the
    body radius and the margin from every obstacle and every set in ``avoided``.

    In 2-D: the exact shortest route between the balls' centres around those sets
    (:func:`mitlnav.plan.route.route`, tangent graph, the inside of both balls unchecked) less both
    radii — any admissible path, extended straight to both centres, is one of the paths the route
    minimises over. Never less than the straight-line gap. In n ≥ 3 (where the sampled route is
    only an upper bound), and when no route exists, the straight-line gap.
    """
    gap = _gap(start, goal)
    names = [n for n in dict.fromkeys((*avoided, *world.obstacles)) if world.ball(n) not in (start, goal)]
    if gap == 0.0 or world.dimension != 2 or not names:
        return gap
    from mitlnav.plan.route import RouteError, route  # numpy: only when a world is planned

    try:
        found = route(
            start.center,
            goal.center,
            [world.ball(n) for n in names],
            clearance=max(world.robot.radius + world.margin, 1e-9),
            workspace_radius=world.workspace_radius,
            goal_radius=goal.radius,
            start_radius=start.radius,
        )
    except RouteError:
        return gap
    return max(gap, found.length - start.radius - goal.radius)


def _ball_of(world: World, name: str) -> Ball:
    return Ball(tuple(world.start), 0.0) if name == "start" else world.ball(name)


def leg(world: World, origin: str, goal: str, avoided: Sequence[str] = ()) -> Leg:
    """The :class:`Leg` from ``origin`` (a region name or ``"start"``) to region ``goal``."""
    a, b = _ball_of(world, origin), world.ball(goal)
    speed = speed_limit(world).value
    distance = leg_distance(world, a, b, avoided)
    return Leg(origin, goal, distance, distance / speed, speed)


def _directions(n: int, count: int) -> list[tuple[float, ...]]:
    """Unit vectors spread over the sphere S^{n−1} (a circle in 2-D, a Fibonacci sphere in 3-D)."""
    out: list[tuple[float, ...]] = []
    if n == 2:
        for i in range(count):
            a = 2.0 * math.pi * i / count
            out.append((math.cos(a), math.sin(a)))
        return out
    golden = math.pi * (3.0 - math.sqrt(5.0))
    for i in range(count):
        z = 1.0 - 2.0 * (i + 0.5) / count
        r = math.sqrt(max(0.0, 1.0 - z * z))
        v = [r * math.cos(golden * i), r * math.sin(golden * i), z] + [0.0] * (n - 3)
        out.append(tuple(v))
    return out


def standoff(
    world: World, region: str, avoided: Sequence[str], toward: Sequence[float] | None = None
) -> Ball:
    """A small ball just outside ``region``, clear of ``avoided`` and of the workspace boundary.

    Candidates sit at ``r + d`` from the region's centre (d = r/2, clipped to [0.05, 1]) in
    directions spread over the sphere; the one that keeps the largest clearance from the other
    sets (at least 2·radius), nearest to ``toward`` among near-ties, is chosen. Its radius is d/5.

    Raises
    ------
    ValueError
        If no direction gives a free standoff (the region is boxed in).
    """
    ball = world.ball(region)
    n = len(ball.center)
    d = min(1.0, max(0.05, 0.5 * ball.radius))
    rad = d / 5.0
    others = [world.ball(m) for m in avoided if m != region]
    best: tuple[float, float, Ball] | None = None
    for u in _directions(n, 72 if n == 2 else 200):
        for scale in (1.0, 0.5, 0.25):
            dist = ball.radius + d * scale
            c = tuple(ball.center[i] + dist * u[i] for i in range(n))
            clear = world.workspace_radius - math.hypot(*c)
            for o in others:
                clear = min(clear, math.dist(c, o.center) - o.radius)
            if clear < 2.0 * rad * scale:
                continue
            away = math.dist(c, toward) if toward is not None else 0.0
            key = (-min(clear, 4.0 * d), away)
            cand = Ball(c, rad * scale)
            if best is None or key < best[:2]:
                best = (key[0], key[1], cand)
            break
    if best is None:
        raise ValueError(f"no free standoff point just outside {region}: it is boxed in by {list(avoided)}")
    return best[2]


def leave_time(world: World | None, region: str) -> float:
    """The least time to get from inside ``region`` to its standoff (radius plus gap, at the speed limit)."""
    if world is None:
        return 0.0
    ball = world.ball(region)
    d = min(1.0, max(0.05, 0.5 * ball.radius))
    return (ball.radius + d) / speed_limit(world).value


MIN_LEG = 0.5
"""Seconds kept for a leg that starts inside its goal (a second visit of the region just visited):
the robot is there, but a task may have left it at the edge of the aim ball."""


def holds_position(world: World, region: str) -> bool:
    """Whether a task mode in ``region`` keeps the robot where it entered (no task, or a hold task)."""
    task = world.regions[region].task
    return task is None or isinstance(task, Hold)


def after_task(world: World, region: str) -> str:
    """Where ``region``'s task leaves the robot: ``"entry"`` (no task or a hold task: where it entered;
    under a disturbance a hold pulls toward the centre, so ``"centre"``),
    ``"centre"`` (a converge task: on its way there from the entry point), ``"anywhere"`` (a circle
    task: anywhere on its circle)."""
    task = world.regions[region].task
    if task is None or isinstance(task, Hold):
        # under a disturbance a hold pulls toward the centre (mitlnav.world.model.HOLD_PULL)
        return "centre" if world.simulation.disturbance is not None else "entry"
    return "centre" if isinstance(task, Converge) else "anywhere"


def flight_time(
    world: World | None,
    origin: str | None,
    goal: str,
    *,
    entered_from: str | None = None,
    drift: bool = False,
    spread: float = 0.0,
) -> float:
    """How long u_γ takes to fly a leg as the preflight walk models it (docs/design.md §4): from
    where the robot is in ``origin`` (the start itself for ``origin=None``) into ``goal``'s aim ball,
    around the obstacles (2-D), at ū = ``SPEED_HEADROOM``·``max_speed`` (the default speed when the
    world gives none), stretched by eq. (9)'s slack (the funnel is in by τ/(1 + s)); a unicycle
    also turns toward the leg (π/``max_turn_rate``, what the walk allows after a task).

    Where the robot is in ``origin``: anywhere in its aim ball after a task that moves it (a circle
    ends on its circle) or when ``entered_from`` is not given; else at its entry point on the side of
    ``entered_from`` (a region or ``"start"``; straight in), or, with ``drift`` (a guard's
    ``not_before`` kept it in the reach mode), anywhere between that point and the centre; ``spread``
    more where a brief task moved it (a circle's arc).

    Not a lower bound like :func:`leg_time`: it is the time the planner gives a leg when it shares
    out a window (patrol timetables, deadlines moved earlier to leave time for what follows).
    Zero without a world; at least :data:`MIN_LEG` within one region.
    """
    if world is None:
        return 0.0
    if origin == goal:
        return MIN_LEG
    a = _ball_of(world, origin or "start")
    b = world.ball(goal)
    aim = max(aim_radius(world, goal), 0.0)
    detour = max(0.0, leg_distance(world, a, b) - _gap(a, b))
    if origin is None:
        far = math.dist(a.center, b.center)
    elif entered_from is not None and entered_from != origin:
        came = _ball_of(world, entered_from).center
        r = max(aim_radius(world, origin), 0.0)
        d = math.dist(came, a.center)
        entry = tuple(c + r * (p - c) / d for c, p in zip(a.center, came, strict=True)) if d > 0 else a.center
        far = math.dist(entry, b.center) + min(spread, 2.0 * r)
        if drift:
            far = max(far, math.dist(a.center, b.center))
    else:
        far = math.dist(a.center, b.center) + max(aim_radius(world, origin), 0.0)
    path = max(far - aim, 0.0) + detour
    seconds = path / (SPEED_HEADROOM * speed_limit(world).value) * (1.0 + FUNNEL_SLACK)
    turn = world.robot.max_turn_rate if world.robot.is_unicycle else None
    if origin is not None and turn:
        seconds += math.pi / turn
    return max(seconds, MIN_LEG)
