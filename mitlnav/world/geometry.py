"""Sphere-world geometry shared by the planner, the preflight and the controllers.

Responsibility: the separation r̄ of Prop. 5 over a family of balls, the shell width δ of eq. (29)
per mode (``mode_delta``, ``task_delta``) and the per-mode warnings where the paper's assumptions
fail (``check_mode_sets``). Pure functions of a :class:`~mitlnav.world.model.World`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mitlnav.world.model import Ball, World

Array = Any  # numpy arrays (float or int)

__all__ = [
    "Separation",
    "separation",
    "positive_separation",
    "overlapping_pairs",
    "check_mode_sets",
    "mode_delta",
    "task_delta",
]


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


_CHUNK = 1 << 20  # candidate pairs examined per numpy batch


def _arrays(balls: Sequence[Ball]) -> tuple[Array, Array]:
    m = len(balls)
    n = len(balls[0].center) if m else 1
    centres = np.array([b.center for b in balls], dtype=float).reshape(m, n)
    radii = np.array([b.radius for b in balls], dtype=float).reshape(m)
    return centres, radii


def _gaps(centres: Array, radii: Array, a: Array, b: Array) -> Array:
    """``‖p_a − p_b‖ − r_a − r_b`` for index arrays ``a``, ``b``."""
    return np.asarray(np.linalg.norm(centres[a] - centres[b], axis=1) - radii[a] - radii[b])


def _candidate_pairs(centres: Array, radii: Array, below: float) -> Iterator[tuple[Array, Array]]:
    """Every index pair ``(i, j)``, ``i < j``, whose gap ``‖pᵢ − pⱼ‖ − rᵢ − rⱼ`` may be ``≤ below``.

    Sort and sweep: the balls' shadows ``[xₖ − rₖ, xₖ + rₖ]`` on the axis of widest spread are sorted by
    their left ends; a pair can have a gap ``≤ below`` only if the later shadow starts at most ``below``
    after the earlier one ends, which is a contiguous run of the sorted order for each ball. Yields a
    superset (the exact test is the caller's), in batches of at most ``_CHUNK`` pairs.
    """
    m = len(radii)
    if m < 2:
        return
    axis = int(np.argmax(np.ptp(centres, axis=0)))
    left = centres[:, axis] - radii
    right = centres[:, axis] + radii
    order = np.argsort(left, kind="stable")
    left_s, right_s = left[order], right[order]
    reach = right_s + below if math.isfinite(below) else np.full(m, np.inf)
    scale = 1e-9 * (float(np.max(np.abs(centres))) + float(np.max(radii)) + 1.0)
    end = np.searchsorted(left_s, reach + scale, side="right")
    counts = np.maximum(end - np.arange(m) - 1, 0)
    start = 0
    while start < m:
        total, stop = 0, start
        while stop < m and (total == 0 or total + counts[stop] <= _CHUNK):
            total += int(counts[stop])
            stop += 1
        idx = np.arange(start, stop)
        cnt = counts[start:stop]
        start = stop
        if total == 0:
            continue
        first = np.repeat(idx, cnt)
        offsets = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        second = first + 1 + offsets
        a, b = order[first], order[second]
        yield np.minimum(a, b), np.maximum(a, b)


def _nearest_pairs(balls: Sequence[Ball], upper: float, *, positive: bool) -> list[tuple[int, int]]:
    """The pairs whose gap is (numerically) the smallest, or the smallest positive one, if it is ``< upper``.

    Returns a few candidate pairs within rounding of the minimum; the caller recomputes them exactly.
    """
    centres, radii = _arrays(balls)
    m = len(radii)
    if m < 2:
        return []
    scale = 1e-9 * (float(np.max(np.abs(centres))) + float(np.max(radii)) + 1.0)
    # an upper bound from neighbours in the sweep order makes the sweep window narrow
    order = np.argsort(centres[:, int(np.argmax(np.ptp(centres, axis=0)))] - radii, kind="stable")
    best = upper
    for k in range(1, min(8, m)):
        g = _gaps(centres, radii, order[:-k], order[k:])
        g = g[g > scale] if positive else g
        if len(g):
            best = min(best, float(np.min(g)))
    found: list[tuple[Array, Array, Array]] = []
    for a, b in _candidate_pairs(centres, radii, best + scale):
        g = _gaps(centres, radii, a, b)
        keep = (g > -scale) if positive else np.ones(len(g), dtype=bool)
        keep &= g <= best + scale
        if np.any(keep):
            kept = g[keep]
            useful = kept[kept > 0.0] if positive else kept
            if len(useful):
                best = min(best, float(np.min(useful)))
            found.append((a[keep], b[keep], kept))
    out: list[tuple[int, int]] = []
    for a, b, g in found:
        near = g <= best + scale
        out.extend(zip(a[near].tolist(), b[near].tolist(), strict=True))
    return sorted(set(out))


def overlapping_pairs(balls: Sequence[Ball]) -> list[tuple[int, int]]:
    """Every index pair ``(i, j)``, ``i < j``, of balls that intersect or touch (``‖pᵢ − pⱼ‖ ≤ rᵢ + rⱼ``).

    Exact (``math.dist``), in lexicographic order; sort and sweep, so ``m`` disjoint balls cost about
    ``m log m`` rather than ``m²``.
    """
    centres, radii = _arrays(balls)
    scale = 1e-9 * (float(np.max(np.abs(centres))) + float(np.max(radii)) + 1.0) if len(radii) else 0.0
    out: list[tuple[int, int]] = []
    for a, b in _candidate_pairs(centres, radii, 0.0):
        near = _gaps(centres, radii, a, b) <= scale
        for i, j in zip(a[near].tolist(), b[near].tolist(), strict=True):
            if _dist(balls[i].center, balls[j].center) <= balls[i].radius + balls[j].radius:
                out.append((i, j))
    return sorted(out)


def _separation(balls: Mapping[str, Ball], workspace_radius: float, *, positive: bool) -> Separation:
    items = list(balls.items())
    best = math.inf
    binding: tuple[str, str] | tuple[str] | tuple[()] = ()
    boundary = [(workspace_radius - _norm(b.center) - b.radius) / 2.0 for _, b in items]
    upper = 2.0 * min([v for v in boundary if v > 0.0 or not positive] + [math.inf])
    for i, j in _nearest_pairs([b for _, b in items], upper, positive=positive):
        (name_i, ball_i), (name_j, ball_j) = items[i], items[j]
        bound = (_dist(ball_i.center, ball_j.center) - ball_i.radius - ball_j.radius) / 2.0
        if (bound > 0.0 or not positive) and bound < best:
            best, binding = bound, (name_i, name_j)
    for (name_i, _), bound in zip(items, boundary, strict=True):
        if (bound > 0.0 or not positive) and bound < best:
            best, binding = bound, (name_i,)
    return Separation(best, binding)


def separation(balls: Mapping[str, Ball], workspace_radius: float) -> Separation:
    """The largest r̄ with ``‖pᵢ − pⱼ‖ ≥ rᵢ + rⱼ + 2r̄`` and ``r_W − ‖pᵢ‖ ≥ rᵢ + 2r̄`` (Prop. 5, eq. 29).

    Prop. 5 states the inequalities strictly, so an admissible δ must satisfy ``0 < δ < r_bar``.
    Ties are broken by order: the first binding pair in the mapping's order wins (for Table I,
    O2–O9 before its mirror O3–O10). The nearest pairs are found by sort and sweep
    (:func:`overlapping_pairs`' method), then recomputed exactly, so 10⁴ balls take milliseconds.

    >>> s = separation({"a": Ball((0.0, 0.0), 1.0), "b": Ball((3.0, 0.0), 1.0)}, 10.0)
    >>> s.r_bar, s.binding
    (0.5, ('a', 'b'))
    """
    return _separation(balls, workspace_radius, positive=False)


def _positive_separation(balls: Mapping[str, Ball], workspace_radius: float) -> Separation:
    """:func:`separation` over the pairs that do not overlap (the smallest *positive* bound)."""
    return _separation(balls, workspace_radius, positive=True)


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


_MAX_LISTED = 10  # overlapping pairs named one by one in the warnings

#: δ below this fraction of the smallest avoided radius is warned about: the δ-shell of eq. (29)
#: is then so thin that a robot coming at a set head-on is turned within a sliver where u_β is
#: stiff enough to collapse RK45's step size (a random world with two grown obstacles 3.4e-4
#: apart, δ = 1.5e-4, stalled at the surface of a third).
THIN_SHELL = 1e-3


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
    pairs = overlapping_pairs([b for _, b in items])
    for i, j in pairs[:_MAX_LISTED]:
        (name_a, a), (name_b, b) = items[i], items[j]
        dist = _dist(a.center, b.center)
        warnings.append(
            f"avoided sets {name_a} and {name_b} overlap (centre distance {dist:.4g} ≤ "
            f"{a.radius + b.radius:.4g}): the sphere-world assumption (Assumption 2) fails "
            "for this mode and the robot can be trapped where their boundaries meet"
        )
    if len(pairs) > _MAX_LISTED:
        warnings.append(f"… and {len(pairs) - _MAX_LISTED} more pairs of overlapping avoided sets")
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
    smallest = min((b.radius for _, b in items), default=math.inf)
    if items and 0.0 < delta < THIN_SHELL * smallest:
        why = _positive_separation(balls, world.workspace_radius)
        warnings.append(
            f"thin δ-shells: δ = {delta:.3g} is under {THIN_SHELL:g} of the smallest avoided radius "
            f"{smallest:.3g} (r̄ = {why.r_bar:.3g}, {why.describe()}): u_β acts only that close to "
            "each surface, where it is stiff, and a run that comes at a set head-on can stall "
            "(docs/numerics.md §5)"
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
