"""Sphere-world geometry shared by the planner, the preflight and the controllers.

Responsibility: the separation r̄ of Prop. 5 over a family of balls, the shell width δ of eq. (29)
per mode (``mode_delta``, ``task_delta``) and the per-mode warnings where the paper's assumptions
fail (``check_mode_sets``). Pure functions of a :class:`~mitlnav.world.model.World`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from mitlnav.world.model import Ball, World

__all__ = ["Separation", "separation", "positive_separation", "check_mode_sets", "mode_delta", "task_delta"]


@dataclass(frozen=True, slots=True)
class Separation:
    """The separation r̄ of Prop. 5 over a named family of balls, and what binds it.

    ``binding`` is the pair ``(a, b)`` when the bound ``(‖p_a − p_b‖ − r_a − r_b)/2`` is the
    smallest, or ``(a,)`` when the workspace-boundary bound ``(r_W − ‖p_a‖ − r_a)/2`` is; it is
    ``()`` for an empty family (then ``r_bar`` is ``inf``). ``r_bar ≤ 0`` means two balls overlap
    (or touch) or a ball leaves the workspace.
    """

    r_bar: float
    binding: tuple[str, str] | tuple[str] | tuple[()]

    def describe(self) -> str:
        """``"binding pair O2–O9"`` or ``"binding set O7 against the workspace boundary"``."""
        if len(self.binding) == 2:
            return f"binding pair {self.binding[0]}–{self.binding[1]}"
        if len(self.binding) == 1:
            return f"binding set {self.binding[0]} against the workspace boundary"
        return "no sets"


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
    return math.dist(a, b)


def _norm(a: Sequence[float]) -> float:
    return math.hypot(*a)


def separation(balls: Mapping[str, Ball], workspace_radius: float) -> Separation:
    """The largest r̄ with ``‖pᵢ − pⱼ‖ ≥ rᵢ + rⱼ + 2r̄`` and ``r_W − ‖pᵢ‖ ≥ rᵢ + 2r̄`` (Prop. 5, eq. 29).

    Prop. 5 states the inequalities strictly, so an admissible δ must satisfy ``0 < δ < r_bar``.
    Ties are broken by order: the first binding pair in the mapping's order wins (for Table I,
    O2–O9 before its mirror O3–O10).

    >>> s = separation({"a": Ball((0.0, 0.0), 1.0), "b": Ball((3.0, 0.0), 1.0)}, 10.0)
    >>> s.r_bar, s.binding
    (0.5, ('a', 'b'))
    """
    items = list(balls.items())
    best = math.inf
    binding: tuple[str, str] | tuple[str] | tuple[()] = ()
    for i, (name_i, ball_i) in enumerate(items):
        for name_j, ball_j in items[i + 1 :]:
            bound = (_dist(ball_i.center, ball_j.center) - ball_i.radius - ball_j.radius) / 2.0
            if bound < best:
                best, binding = bound, (name_i, name_j)
    for name_i, ball_i in items:
        bound = (workspace_radius - _norm(ball_i.center) - ball_i.radius) / 2.0
        if bound < best:
            best, binding = bound, (name_i,)
    return Separation(best, binding)


def _positive_separation(balls: Mapping[str, Ball], workspace_radius: float) -> Separation:
    """:func:`separation` over the pairs that do not overlap (the smallest *positive* bound)."""
    items = list(balls.items())
    best = math.inf
    binding: tuple[str, str] | tuple[str] | tuple[()] = ()
    for i, (name_i, ball_i) in enumerate(items):
        for name_j, ball_j in items[i + 1 :]:
            bound = (_dist(ball_i.center, ball_j.center) - ball_i.radius - ball_j.radius) / 2.0
            if 0.0 < bound < best:
                best, binding = bound, (name_i, name_j)
    for name_i, ball_i in items:
        bound = (workspace_radius - _norm(ball_i.center) - ball_i.radius) / 2.0
        if 0.0 < bound < best:
            best, binding = bound, (name_i,)
    return Separation(best, binding)


def positive_separation(balls: Mapping[str, Ball], workspace_radius: float) -> Separation:
    """r̄ of Prop. 5 over the pairs that do not overlap (the smallest positive bound; ``inf`` if none)."""
    return _positive_separation(balls, workspace_radius)


def _avoided_balls(world: World, avoided: Iterable[str]) -> dict[str, Ball]:
    balls: dict[str, Ball] = {}
    for name in avoided:
        if name not in world.regions and name not in world.obstacles:
            raise KeyError(f"unknown region or obstacle {name!r}")
        balls[name] = world.ball(name)
    return balls


def mode_delta(world: World, avoided: Sequence[str], goal: str | Ball | None = None) -> float:
    """The δ of eq. (29) for one mode: the user's ``controller.delta``, or auto.

    Auto (``delta: auto``) is ``0.9·min(r̄, c_goal)`` where r̄ is the separation of the avoided
    family (Prop. 5) and ``c_goal`` the clearance of the goal centre from the avoided sets, so
    that the goal lies outside every δ-shell (docs/numerics.md §5). Where avoided sets overlap
    (r̄ ≤ 0, the paper's B against O1/O2), no δ satisfies Prop. 5; the smallest positive
    pairwise bound is used instead so the run can still go ahead (``check_mode_sets`` warns).
    Falls back to ``0.9·r_W/2`` when nothing is avoided.
    """
    if world.controller.delta is not None:
        return world.controller.delta
    balls = _avoided_balls(world, avoided)
    candidates = [_positive_separation(balls, world.workspace_radius).r_bar]
    if goal is not None:  # a region's name, or a point goal's ball (leave modes, via points)
        centre = world.ball(goal).center if isinstance(goal, str) else goal.center
        clearances = [_dist(centre, b.center) - b.radius for n, b in balls.items() if n != goal]
        candidates += [c for c in clearances if c > 0.0]
    bound = min(candidates)
    if not math.isfinite(bound):
        bound = world.workspace_radius / 2.0
    return 0.9 * bound


def check_mode_sets(world: World, avoided: Sequence[str], goal: str | None = None) -> list[str]:
    """Preflight warnings for one mode that avoids ``avoided`` at once while heading for ``goal``.

    Checks, in order: avoided sets that overlap (the sphere-world Assumption 2 fails for the
    family), ``δ ≥ r̄`` (Prop. 5; names the binding pair), the goal centre inside an avoided
    set or its δ-shell (u_β then acts at x_d, where ∇β is discontinuous, docs/numerics.md §5), and
    the goal region overlapping an avoided set. Returns plain strings; the caller prints them.
    """
    balls = _avoided_balls(world, avoided)
    warnings: list[str] = []
    items = list(balls.items())
    for i, (name_a, a) in enumerate(items):
        for name_b, b in items[i + 1 :]:
            dist = _dist(a.center, b.center)
            if dist <= a.radius + b.radius:
                warnings.append(
                    f"avoided sets {name_a} and {name_b} overlap (centre distance {dist:.4g} ≤ "
                    f"{a.radius + b.radius:.4g}): the sphere-world assumption (Assumption 2) fails "
                    "for this mode and the robot can be trapped where their boundaries meet"
                )
    sep = separation(balls, world.workspace_radius)
    delta = mode_delta(world, avoided, goal)
    if items and sep.r_bar > 0.0 and delta >= sep.r_bar:
        warnings.append(
            f"δ = {delta:.4g} ≥ r̄ = {sep.r_bar:.4f} ({sep.describe()}): Prop. 5 needs 0 < δ < r̄, "
            "so its collision-avoidance guarantee does not hold in this mode"
        )
    elif items and sep.r_bar <= 0.0:
        rest = _positive_separation(balls, world.workspace_radius)
        if rest.binding and delta >= rest.r_bar:
            warnings.append(
                f"δ = {delta:.4g} ≥ r̄ = {rest.r_bar:.4f} ({rest.describe()}, not counting the "
                "overlapping sets): Prop. 5 needs 0 < δ < r̄"
            )
    if goal is not None:
        g = world.ball(goal)
        inside: list[str] = []
        shells: list[str] = []
        overlaps: list[str] = []
        for name, b in items:
            if name == goal:
                continue
            dist = _dist(g.center, b.center)
            if dist <= b.radius:
                inside.append(name)
            elif dist < b.radius + delta:
                shells.append(f"{name} ({dist - b.radius:.4g} from its surface)")
            if dist <= g.radius + b.radius:
                overlaps.append(f"{name} (centre distance {dist:.4g} ≤ {g.radius + b.radius:.4g})")
        if inside:
            warnings.append(f"the centre of goal {goal} lies inside avoided set(s) {', '.join(inside)}")
        if shells:
            warnings.append(
                f"the centre of goal {goal} lies in the δ-shell (δ = {delta:.4g}) of {', '.join(shells)}: "
                "u_β acts at the goal, where ∇β is discontinuous"
            )
        if overlaps:
            warnings.append(f"goal region {goal} overlaps avoided set(s) {', '.join(overlaps)}")
    return warnings


def task_delta(world: World, avoided: tuple[str, ...], goal: str) -> tuple[float, str | None]:
    """δ of eq. (29) in a task mode, and a note when it differs from the world's δ.

    Assumption 4 asks that the task keep the robot in its ball; u_β is added in task modes
    (CDC Fig. 3) only to guard against obstacles, so its δ-shells are kept off the task's ball:
    δ ≤ 0.9·(gap between the ball and the nearest avoided set). Without this the paper's task-A
    circle, which passes 0.132 from O9 and O10, is squashed toward the centre (and with δ = 10
    it is crushed onto the centre, where the circle law is singular).
    """
    delta = mode_delta(world, avoided, goal)
    ball = world.ball(goal)
    gaps = [
        math.dist(ball.center, world.ball(n).center) - world.ball(n).radius - ball.radius
        for n in avoided
        if n != goal
    ]
    gaps = [g for g in gaps if g > 0]
    if not gaps or delta <= 0.9 * min(gaps):
        return delta, None
    reduced = 0.9 * min(gaps)
    note = None
    if world.controller.delta is not None:
        note = (
            f"δ = {delta:g} reduced to {reduced:.4g} in the task mode at {goal}, so that no δ-shell "
            f"reaches {goal}'s ball and u_β cannot bend the task (Assumption 4)"
        )
    return reduced, note
