"""Guidance: keep the paper's controllers away from the configurations they cannot handle.

Responsibility: ``HybridAutomaton, World → HybridAutomaton`` with the risky reach modes split into
legs through via-points (docs/guidance.md). Pure geometry: no integrator.

The sphere-world field (29)–(32) is trap-free only when the avoided sets are disjoint and δ-separated
(Assumption 2, Prop. 5). Where sets overlap (the paper's B against O1 and O2) a robot sliding around
one of them runs into the other and stops where their boundaries meet. For each reach mode,
:func:`trap` predicts that slide — the limit δ → 0 of the field: straight toward x_d, then along the
hit ball, in the plane of x, the ball's centre and x_d, until x_d is in sight — from the mode's
nominal entry (the start, or the previous region's centre) with every avoided set inflated by the
mode's δ. When the slide runs into another inflated set, the mode is *guided*: a route
(:func:`mitlnav.plan.route.route`) with the sets inflated by ``s = min(δ, 0.9·r̄)`` (plus the body
radius, the margin and a unicycle's ℓ) gives the via-points; each leg is a u_γ funnel (eq. 15) to the next via-point
with a share of the mode's time budget in proportion to its length, and the region's own reach mode
becomes the last leg. On a guided approach u_β keeps the shell width ``δ_leg = 0.9·(s/2 − ε)``
(ε = s/8, the via-point's arrival radius), less than the route's clearance s/2 less ε, so no shell
ever reaches the straight legs and no local minimum can be met. Modes whose straight approach is
predicted to be clear are left exactly as they are (Section V from [−4, 11] is unchanged).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from mitlnav.errors import WorldError
from mitlnav.plan.automaton import (
    REGION_KINDS,
    Flow,
    Guard,
    HybridAutomaton,
    Invariant,
    Mode,
    point_text,
    with_legs,
)
from mitlnav.plan.route import Route, RouteError, route
from mitlnav.world.geometry import mode_delta, positive_separation
from mitlnav.world.inflate import aim_radius, inflation
from mitlnav.world.model import Ball, World

__all__ = [
    "Approach",
    "Guide",
    "GuidanceError",
    "trap",
    "guide_of",
    "approach",
    "approach_trapped",
    "route_at_run_time",
    "refine",
    "describe_route",
    "travel_distance",
]

Array = NDArray[np.float64]


class GuidanceError(WorldError):
    """A reach whose straight approach would be trapped and for which no free route exists."""


@dataclass(frozen=True, slots=True)
class Approach:
    """One guided reach: the mode, its nominal entry, why it was guided and the route it follows.

    ``clearance`` is the route's inflation s (without the body), ``delta`` the δ of eq. (29) on its
    legs, ``radius`` the via-points' arrival radius ε, ``shares`` each leg's cumulative share of the
    time budget.
    """

    mode: str
    entry: tuple[float, ...]
    reason: str
    route: Route
    clearance: float
    delta: float
    radius: float
    shares: tuple[float, ...]

    def describe(self) -> str:
        vias = len(self.route.via)
        return (
            f"{self.mode}: guided — {self.reason}; {vias} via-point{'s' if vias != 1 else ''} along a "
            f"{self.route.length:.4g}-long route ({self.route.method}, clearance {self.clearance:.3g}), "
            f"time split in proportion to length (shares {', '.join(f'{s:.3g}' for s in self.shares)})"
        )


def _first_hit(p: Array, q: Array, centres: Array, radii: Array) -> tuple[int, float] | None:
    """The first inflated ball the segment p → q enters, and where (its parameter t ∈ [0, 1])."""
    d = q - p
    dd = float(d @ d)
    best: tuple[int, float] | None = None
    for i in range(len(radii)):
        w = p - centres[i]
        c = float(w @ w) - float(radii[i]) ** 2
        if c <= 0.0:
            return i, 0.0
        b = float(w @ d)
        disc = b * b - dd * c
        if dd == 0.0 or disc <= 0.0:
            continue
        t = (-b - math.sqrt(disc)) / dd
        if 0.0 <= t <= 1.0 and (best is None or t < best[1]):
            best = (i, t)
    return best


def _plane(e1: Array, g: Array) -> list[Array]:
    """Unit vectors ⊥ e1 toward g (the side the field slides to); both sides when g is on e1's line."""
    perp = g - float(g @ e1) * e1
    if float(np.linalg.norm(perp)) > 1e-9 * max(1.0, float(np.linalg.norm(g))):
        return [perp / np.linalg.norm(perp)]
    for k in range(e1.shape[0]):
        v = np.zeros_like(e1)
        v[k] = 1.0
        v = v - float(v @ e1) * e1
        if float(np.linalg.norm(v)) > 1e-6:
            v = v / np.linalg.norm(v)
            return [v, -v]
    return []  # pragma: no cover - n ≥ 2 always has a perpendicular


def trap(
    x: Sequence[float],
    goal: Sequence[float],
    goal_radius: float,
    balls: Sequence[Ball],
    names: Sequence[str],
    inflation: float,
    *,
    max_slides: int = 32,
    conclusive: bool = False,
) -> str | None:
    """Predict whether the sphere-world field (29)–(32) from ``x`` toward ``goal`` meets a local minimum.

    Follows the field's limit path: straight toward x_d until an inflated ball is hit, then around
    it on the arc (in the plane of the hit point, the centre and x_d, on the robot's side; both
    sides when x_d is straight behind) up to the tangent point from x_d, then straight again. Returns
    why (``"the slide around B runs into O1"``) when an arc enters another inflated ball — there
    the two boundaries meet and the field stops — or None when the path reaches the goal's ball.
    A path that is still sliding after ``max_slides`` arcs is reported as a trap too, unless
    ``conclusive`` (then only a meeting of two boundaries counts).
    """
    p = np.asarray(x, dtype=float)
    xd = np.asarray(goal, dtype=float)
    centres = np.array([b.center for b in balls], dtype=float).reshape(-1, p.shape[0])
    radii = np.array([b.radius for b in balls], dtype=float) + inflation
    for _ in range(max_slides):
        length = float(np.linalg.norm(xd - p))
        if length <= goal_radius:
            return None
        hit = _first_hit(p, p + (xd - p) * (1.0 - goal_radius / length), centres, radii)
        if hit is None:
            return None
        i, t = hit
        h = p + t * (xd - p) * (1.0 - goal_radius / length)
        c = centres[i]
        u = h - c
        rad = max(float(np.linalg.norm(u)), 1e-12)
        e1 = u / rad
        g = xd - c
        sides = _plane(e1, g)
        ends: list[Array] = []
        for e2 in sides:
            a, b = float(g @ e1), float(g @ e2)
            dist = math.hypot(a, b)
            phi_goal = math.atan2(b, a) % (2 * math.pi)
            phi = max(phi_goal - math.acos(min(1.0, rad / dist)) if dist > rad else phi_goal, 0.0)
            ang = np.linspace(0.0, phi, max(2, math.ceil(phi / 0.02) + 1))
            arc = c + rad * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
            gap = np.linalg.norm(arc[:, None, :] - centres[None], axis=-1) - radii
            gap[:, i] = np.inf
            worst = np.min(gap, axis=0)
            if np.any(worst < 0.0):
                j = int(np.argmin(worst))
                return f"the slide around {names[i]} runs into {names[j]} (their inflated boundaries meet)"
            if dist <= rad:
                return None  # the goal's centre lies in this ball's inflation: the slide ends at the goal
            ends.append(c + rad * (1.0 + 1e-6) * (math.cos(phi) * e1 + math.sin(phi) * e2))
        p = ends[0]
    return None if conclusive else f"the path toward the goal keeps sliding ({max_slides} slides)"


def _nominal_entries(h: HybridAutomaton, world: World) -> dict[str, tuple[float, ...]]:
    """Where each reach mode is entered, nominally: the start (a unicycle's controlled point, ℓ ahead of
    it toward the first goal), or the previous region's centre."""
    out: dict[str, tuple[float, ...]] = {}
    here: tuple[float, ...] = tuple(float(v) for v in world.start)
    goal = h.mode(h.initial).flow.goal
    if world.robot.is_unicycle and goal is not None:  # the controlled point, ℓ ahead toward the first goal
        d = np.subtract(world.ball(goal).center, here)
        norm = float(np.linalg.norm(d))
        if norm > 0.0:
            here = tuple(float(v) for v in np.asarray(here) + world.robot.lookahead * d / norm)
    q: str | None = h.initial
    seen: set[str] = set()
    while q is not None and q not in seen:
        seen.add(q)
        m = h.mode(q)
        if m.kind == "reach":
            out[q] = here
        if m.region is not None and m.kind in REGION_KINDS:
            here = tuple(float(v) for v in world.ball(m.region).center)
        elif m.kind == "leave" and m.flow.point is not None and m.flow.point.center is not None:
            here = m.flow.point.center  # a leave ends at its standoff point
        nxt = [v for v, g, _ in h.successors(q) if g.kind != "violation"]
        q = nxt[0] if nxt else None
    return out


def _shares(points: tuple[tuple[float, ...], ...], goal_radius: float) -> tuple[float, ...]:
    """Each leg's cumulative share of the time budget, in proportion to length (the last leg ends at the
    goal's guard sphere)."""
    p = np.asarray(points, dtype=float)
    lengths = np.linalg.norm(np.diff(p, axis=0), axis=1)
    lengths[-1] = max(float(lengths[-1]) - goal_radius, 0.0)
    total = float(np.sum(lengths))
    cum = np.cumsum(lengths) / total if total > 0 else np.linspace(0, 1, len(lengths) + 1)[1:]
    return tuple(float(v) for v in cum[:-1])


@dataclass(frozen=True, slots=True)
class Guide:
    """What routing one reach mode needs, whatever the start (docs/guidance.md): its goal, the sets it
    avoids (without the goal) and their balls, how much the controllers see them grown (the body, the
    margin, a unicycle's ℓ), the guard's radius, the mode's δ (eq. 29) and the route's clearance
    s = min(δ, 0.9·r̄) — r̄ of Prop. 5 over the pairs that do not overlap."""

    mode: str
    goal: str
    avoided: tuple[str, ...]
    balls: tuple[Ball, ...]
    body: float
    guard_radius: float
    delta: float
    clearance: float
    workspace_radius: float
    world_path: str | None


def guide_of(world: World, m: Mode, clearance: float | None = None) -> Guide | None:
    """The :class:`Guide` of reach mode ``m`` (None when it avoids nothing but its goal); ``clearance``
    overrides the route's s (the automaton's :attr:`~mitlnav.plan.automaton.Flow.guide`)."""
    goal_name = m.flow.attract
    if goal_name is None:
        return None
    avoided = tuple(n for n in m.flow.avoid if n != goal_name)
    if not avoided:
        return None
    balls = tuple(world.ball(n) for n in avoided)
    delta = mode_delta(world, avoided, goal_name)
    if clearance is None:
        rbar = positive_separation(dict(zip(avoided, balls, strict=True)), world.workspace_radius).r_bar
        clearance = min(delta, 0.9 * rbar) if math.isfinite(rbar) else delta
    return Guide(
        m.name,
        goal_name,
        avoided,
        balls,
        inflation(world),  # radius + margin (+ ℓ): the growth the controllers see
        aim_radius(world, goal_name),
        delta,
        float(clearance),
        world.workspace_radius,
        str(world.path) if world.path else None,
    )


def approach(g: Guide, goal: Ball, entry: Sequence[float] | Array) -> Approach | None:
    """The guided approach of ``g``'s mode from ``entry``, or None when the straight one is clear.

    The slide predictor (:func:`trap`) runs from ``entry`` with every avoided set inflated by the
    mode's δ and the body; when it predicts a trap, a route (:func:`~mitlnav.plan.route.route`)
    with the sets inflated by s (then s/4, which opens passages s closes) plus the body gives the
    via-points, each leg's share of the time budget in proportion to its length, the via-points'
    arrival radius ε = s/8 and the legs' δ = 0.9·(s/2 − ε).

    Raises
    ------
    GuidanceError
        When the approach would be trapped and no route exists (the goal or the entry is enclosed).
    """
    here = tuple(float(v) for v in entry)
    why = trap(here, goal.center, g.guard_radius, g.balls, g.avoided, g.delta + g.body)
    if why is None:
        return None
    found: Route | None = None
    error: RouteError | None = None
    s = g.clearance
    for clearance in (g.clearance, g.clearance / 4):
        try:
            found = route(
                here,
                goal.center,
                g.balls,
                clearance=clearance + g.body,
                workspace_radius=g.workspace_radius,
                goal_radius=g.guard_radius,
            )
            s = clearance
            break
        except RouteError as e:
            error = e
    if found is None:
        raise GuidanceError(
            f"mode {g.mode}: the straight approach from {list(here)} to {g.goal} would be trapped "
            f"({why}; the sphere-world field (29)–(32) has a local minimum there), and {error}",
            path=g.world_path,
        )
    eps = s / 8.0
    return Approach(
        g.mode, here, why, found, s, 0.9 * (s / 2.0 - eps), eps, _shares(found.points, g.guard_radius)
    )


def approach_trapped(g: Guide, goal: Ball, entry: Sequence[float] | Array) -> bool:
    """Whether the straight approach of ``g``'s mode from ``entry`` runs into a trap: two inflated
    boundaries that meet on its way (:func:`trap`, conclusive — a check on the way, from wherever the
    robot is, even in contact with a shell, acts only on a definite trap)."""
    here = tuple(float(v) for v in entry)
    why = trap(here, goal.center, g.guard_radius, g.balls, g.avoided, g.delta + g.body, conclusive=True)
    return why is not None


def _guide(world: World, m: Mode, entry: tuple[float, ...]) -> Approach | None:
    """The guided approach of reach mode ``m`` from ``entry``, or None when the straight one is clear."""
    g = guide_of(world, m, m.flow.guide)
    if g is None:
        return None
    return approach(g, world.ball(g.goal), entry)


def route_at_run_time(h: HybridAutomaton, world: World) -> HybridAutomaton:
    """``h`` with every reach mode that avoids sets besides its goal marked to be routed when flown
    (:attr:`~mitlnav.plan.automaton.Flow.guide`: the route's clearance s, from its sets alone): the
    engines run the slide predictor from the robot's actual state when such a mode is entered, and
    route it through via-points when it would be trapped (docs/guidance.md)."""
    modes = []
    changed = False
    for m in h.mode_table:
        if m.kind == "reach" and m.flow.guide is None:
            g = guide_of(world, m)
            if g is not None:
                m = replace(m, flow=replace(m.flow, guide=g.clearance))
                changed = True
        modes.append(m)
    if not changed:
        return h
    return HybridAutomaton(
        tuple(modes),
        h.transition_table,
        h.initial,
        h.dimension,
        h.start,
        h.decomposition,
        h.decomposition_numeric,
        dict(h.event_windows),
        dict(h.balls),
    )


def refine(h: HybridAutomaton, world: World) -> tuple[HybridAutomaton, tuple[Approach, ...]]:
    """Split every reach mode whose straight approach from its nominal entry (the world's start, or the
    previous region's centre) is predicted to be trapped into guided legs: the example of what the
    engines do at run time from the world's start (:func:`route_at_run_time`), shown by ``compile
    --world`` and walked by the preflight.

    Returns the refined automaton (``h`` itself when no mode needs guidance) and the guided approaches.

    Raises
    ------
    GuidanceError
        When a mode would be trapped and no route exists (the goal or the entry is enclosed).
    """
    entries = _nominal_entries(h, world)
    approaches: list[Approach] = []
    legs: dict[str, tuple[tuple[Mode, Guard], ...]] = {}
    replaced: dict[str, Mode] = {}
    for m in h.modes():
        if m.kind != "reach" or m.name not in entries:
            continue
        a = _guide(world, m, entries[m.name])
        if a is None:
            continue
        approaches.append(a)
        replaced[m.name] = replace(m, flow=replace(m.flow, delta=a.delta))
        pieces: list[tuple[Mode, Guard]] = []
        for k, (via, share) in enumerate(zip(a.route.via, a.shares, strict=True), start=1):
            flow = Flow(
                deadline=m.flow.deadline,
                avoid=m.flow.avoid,
                via=via,
                share=share,
                origin=m.start,
                delta=a.delta,
            )
            leg = Mode(
                f"{m.name}@{k}",
                "leg",
                flow,
                Invariant(free_of=m.invariant.free_of, until_text=flow.by_text(True)),
                m.region,
                m.start,
                None,
            )
            pieces.append((leg, Guard("arrive", m.region, point=via, radius=a.radius)))
        if pieces:
            legs[m.name] = tuple(pieces)
    if not approaches:
        return h, ()
    return with_legs(h, legs, replaced), tuple(approaches)


def travel_distance(world: World, start: Sequence[float], goal: str, avoided: Sequence[str] = ()) -> float:
    """A lower bound on the length of any collision-free path from ``start`` into region ``goal``.

    The robot's centre must keep the body radius and the margin from every avoided set (and every
    obstacle). In 2-D this is the exact shortest route to the goal's centre (tangent graph, the goal
    ball unchecked) less the goal's radius: a path that enters the ball, extended straight to the
    centre, is one of the paths the route minimises over. In n ≥ 3 the sampled route is only an
    upper bound, so the straight distance less the radius is returned. At the speed limit v_max
    the time to reach ``goal`` is at least this over v_max (the deadline check of a schedule).
    Raises :class:`RouteError` when ``goal`` cannot be reached at all.
    """
    g = world.ball(goal)
    x = np.asarray(start, dtype=float)
    straight = max(float(np.linalg.norm(np.asarray(g.center) - x)) - g.radius, 0.0)
    if world.dimension != 2 or straight == 0.0:
        return straight
    names = [n for n in dict.fromkeys((*avoided, *world.obstacles)) if n != goal]
    found = route(
        tuple(float(v) for v in x),
        g.center,
        [world.ball(n) for n in names],
        clearance=max(world.robot.radius + world.margin, 1e-9),
        workspace_radius=world.workspace_radius,
        goal_radius=g.radius,
    )
    return max(found.length - g.radius, straight)


def describe_route(a: Approach) -> str:
    """The via-points of an approach as text: ``(6.27, 5.18) → (8.2, 3) → …``."""
    return " → ".join(point_text(p) for p in a.route.points)
