"""Refusals before a run: worlds in which no plan can keep the margin, fit the body, or meet the speed limit.

Responsibility: ``HybridAutomaton, World → None or WorldError`` (exit 2, "refused"). What is
checked, on the sets grown by the body radius and the margin (:mod:`mitlnav.world.inflate`):

* the start (the unicycle's controlled point) is outside every grown obstacle and inside the
  shrunk workspace;
* every goal region is larger than the margin (its aim radius r − margin (− ℓ) is positive), and
  its centre, where u_γ and a converge task drive to, lies outside every grown obstacle;
* a circle task is not faster than ``max_speed``; under a disturbance ‖w‖ ≤ d a circle task still
  fits inside the margin (its radius error is at most d/k_radial) and a converge task is stronger
  than d at the margin (k·√(r − margin) > d);
* (whether each leg can be flown at ``max_speed`` within its window is the scheduler's travel-time
  check, :mod:`mitlnav.plan.travel`; :func:`leg_speeds` gives the preflight the legs' windows for
  its warning about u_γ's own speed.)
"""

from __future__ import annotations

import math

from mitlnav.errors import WorldError
from mitlnav.plan.automaton import REGION_KINDS, HybridAutomaton
from mitlnav.world.geometry import overlapping_pairs
from mitlnav.world.inflate import aim_radius, inflated, inflation
from mitlnav.world.model import CIRCLE_RADIAL_GAIN, Ball, Circle, Converge, World

__all__ = ["refuse_infeasible", "leg_speeds", "body_warnings"]


def _fail(world: World, key: str | None, reason: str) -> WorldError:
    return WorldError(reason, path=str(world.path) if world.path else "<world>", key=key)


def _body(world: World) -> str:
    r = world.robot
    parts = [f"margin {world.margin:g}"]
    if r.radius:
        parts.insert(0, f"body radius {r.radius:g}")
    if r.is_unicycle:
        parts.append(f"lookahead ℓ = {r.lookahead:g}")
    return " + ".join(parts) + f" = {inflation(world):g}"


def refuse_infeasible(h: HybridAutomaton, world: World) -> None:
    """Raise :class:`WorldError` when the world cannot be flown with the body, the margin and the limits."""
    grown = inflated(world)
    point = _start_point(h, world)
    if math.hypot(*point) >= grown.workspace_radius:
        raise _fail(world, "start", f"the start is within the {_body(world)} of the workspace boundary")
    for name, ob in grown.obstacles.items():
        if math.dist(point, ob.ball.center) <= ob.ball.radius:
            clearance = math.dist(point, world.ball(name).center) - world.ball(name).radius
            raise _fail(
                world,
                "start",
                f"the start is {clearance:.4g} from obstacle {name}, not more than the {_body(world)}",
            )
    goals = {m.flow.goal for m in h.modes() if m.kind in REGION_KINDS and m.flow.goal is not None}
    for goal in sorted(goals):
        if aim_radius(world, goal) <= 0.0:
            raise _fail(
                world,
                f"regions.{goal}.radius",
                f"region {goal} (radius {world.ball(goal).radius:g}) is not larger than the margin "
                f"{world.margin:g}{' + ℓ' if world.robot.is_unicycle else ''}: it cannot be entered that deep",
            )
        centre = world.ball(goal).center
        for name, ob in grown.obstacles.items():
            if math.dist(centre, ob.ball.center) <= ob.ball.radius:
                raise _fail(
                    world,
                    f"regions.{goal}",
                    f"the centre of region {goal}, where the controllers drive to, is within the "
                    f"{_body(world)} of obstacle {name}",
                )
        task = world.regions[goal].task
        limit = world.robot.max_speed
        w = world.simulation.disturbance
        d = w.bound if w is not None else 0.0
        if d > 0.0 and isinstance(task, Circle) and aim_radius(world, goal) - d / CIRCLE_RADIAL_GAIN <= 0.0:
            raise _fail(
                world,
                "simulation.disturbance.bound",
                f"a disturbance of {d:g} moves the circle task's radius by up to {d / CIRCLE_RADIAL_GAIN:g}, "
                f"more than region {goal} leaves inside its margin ({aim_radius(world, goal):.4g})",
            )
        if d > 0.0 and isinstance(task, Converge) and task.gain * math.sqrt(aim_radius(world, goal)) <= d:
            raise _fail(
                world,
                "simulation.disturbance.bound",
                f"a disturbance of {d:g} is stronger than region {goal}'s converge task at its margin "
                f"(k·√(r − margin) = {task.gain * math.sqrt(aim_radius(world, goal)):.4g}): it cannot hold the ball",
            )
        if isinstance(task, Circle) and limit is not None and task.speed > limit:
            raise _fail(
                world,
                f"regions.{goal}.task.circle.speed",
                f"the circle task's speed {task.speed:g} exceeds robot.max_speed = {limit:g}",
            )


def _start_point(h: HybridAutomaton, world: World) -> tuple[float, ...]:
    """The controlled point at the start: the start itself, or ℓ ahead of it toward the first goal."""
    if not world.robot.is_unicycle:
        return world.start
    goal = h.mode(h.initial).flow.goal
    x, y = world.start
    theta = 0.0
    if goal is not None:
        gx, gy = world.ball(goal).center
        if (gx, gy) != (x, y):
            theta = math.atan2(gy - y, gx - x)
    ell = world.robot.lookahead
    return (x + ell * math.cos(theta), y + ell * math.sin(theta))


def leg_speeds(h: HybridAutomaton, world: World) -> list[tuple[str, float, float, float, float]]:
    """Per reach leg: (mode, distance lower bound, earliest start, deadline, speed needed).

    Walks the plan from q0 with every τ at its earliest possible time at ``max_speed`` (or 0 s of
    travel without a limit): a leg starts where the previous goal's aim ball is, or at the start.
    """
    limit = world.robot.max_speed
    if limit is None:
        return []
    events: dict[str, float] = {}
    where = Ball(_start_point(h, world), 0.0)
    t = 0.0
    q = h.initial
    seen: set[str] = set()
    out: list[tuple[str, float, float, float, float]] = []
    while q not in seen:
        seen.add(q)
        mode = h.mode(q)
        succ = {g.kind: (tgt, g, r) for tgt, g, r in h.successors(q)}
        try:
            if mode.kind == "reach" and "enter" in succ:
                tgt, guard, reset = succ["enter"]
                region = guard.region or ""
                aim = Ball(world.ball(region).center, max(aim_radius(world, region), 0.0))
                dist = max(0.0, math.dist(where.center, aim.center) - where.radius - aim.radius)
                deadline = mode.flow.deadline.resolve(events) if mode.flow.deadline else math.inf
                window = deadline - t
                need = dist / window if window > 0 else (math.inf if dist > 0 else 0.0)
                out.append((q, dist, t, deadline, need))
                release = max([b.resolve(events) for b in guard.not_before] + [-math.inf])
                t = max(t + dist / limit, release)
                events[reset.event or ""] = t
                where = aim
                q = tgt
            elif mode.kind == "task" and "elapsed" in succ:
                tgt, guard, _ = succ["elapsed"]
                if guard.time is None or guard.time.is_infinite:
                    break
                t = max(t, guard.time.resolve(events))
                q = tgt
            else:
                break
        except KeyError:  # a bound on an event this walk has not met (another branch): stop here
            break
    return out


def body_warnings(world: World) -> list[str]:
    """Pairs of obstacles (and obstacles and the workspace boundary) too close for the body to pass
    between: grown by the body radius and the margin they touch, so Assumption 2 fails for the grown
    family and u_β (eq. 29) can trap the robot where they meet. A warning, not a refusal: the plan
    may never need that gap (a guided reach routes around it, or refuses when it cannot)."""
    grown = inflated(world)
    out: list[str] = []
    names = list(grown.obstacles)
    balls = [grown.ball(n) for n in names]
    for na, a in zip(names, balls, strict=True):
        if math.hypot(*a.center) + a.radius >= grown.workspace_radius:
            out.append(
                f"obstacle {na} grown by the {_body(world)} reaches the shrunk workspace boundary: the body "
                "cannot pass between them (Assumption 2 fails for the grown sets)"
            )
    for i, j in overlapping_pairs(balls):  # sort and sweep: grown balls that meet
        na, nb = names[i], names[j]
        gap = math.dist(balls[i].center, balls[j].center) - world.ball(na).radius - world.ball(nb).radius
        out.append(
            f"obstacles {na} and {nb} are {gap:.4g} apart, not more than twice the {_body(world)}: "
            "the body cannot pass between them (Assumption 2 fails for the grown sets)"
        )
    return out
