"""Free-space routes in a sphere world: a collision-free polyline from a start to a goal.

Responsibility: ``start, goal, balls, clearance → Route`` — pure geometry over balls (numpy only).
The sets are inflated by ``clearance`` (the body radius and margin, and the width the guidance
keeps free of the δ-shells of eq. 29); the route stays outside every inflated ball and inside the
workspace ball shrunk by the same amount.

* In 2-D the route is exact: a shortest path (Dijkstra) on the *tangent graph* of the inflated
  circles — tangent segments from the start and the goal, the bitangents of every pair of circles,
  and the arcs between tangent points on each circle (the free space's shortest paths are made of
  exactly these pieces). :attr:`Route.length` is the true length with the arcs; the polyline the
  robot follows (:attr:`Route.points`) replaces each arc by inscribed chords whose sagitta is at
  most a quarter of the clearance, so it keeps at least three quarters of it.
* In n ≥ 3 the route is a shortest path on a visibility graph over points sampled on spheres a
  little outside the inflated ones (a Fibonacci lattice per sphere) plus the start and the goal:
  an upper bound of the shortest path, tending to it as the samples grow.

The goal may be a ball (``goal_radius`` > 0, a region): the part of the last segment inside that
ball is not checked, so a region that overlaps an obstacle can still be approached from its free
side. A start closer than ``clearance`` to a set (a mode that begins next to an obstacle) has its
first segment checked against that set inflated by only half the start's clearance.
No route → :class:`RouteError` (the goal is enclosed, or the start is).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mitlnav.errors import MitlError
from mitlnav.world.model import Ball

__all__ = ["Route", "RouteError", "route", "segment_clearance"]

Array = NDArray[np.float64]

_TOL = 1e-9


class RouteError(MitlError):
    """No collision-free route exists between two points (the goal or the start is enclosed)."""


@dataclass(frozen=True, slots=True)
class Route:
    """A collision-free route: the polyline ``points`` (start first, goal last) and its length.

    ``length`` is the length of the path the graph search found (with exact arcs in 2-D);
    ``polyline_length`` that of ``points`` (chords, ≤ ``length`` in 2-D). ``method`` names the graph.
    """

    points: tuple[tuple[float, ...], ...]
    length: float
    method: str

    @property
    def via(self) -> tuple[tuple[float, ...], ...]:
        """The interior vertices: the via-points a robot passes on its way."""
        return self.points[1:-1]

    @property
    def polyline_length(self) -> float:
        p = np.asarray(self.points, dtype=float)
        return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def segment_clearance(a: Array, b: Array, centres: Array, radii: Array) -> Array:
    """Distance from the segment [a, b] to each ball's surface (negative inside), shape (m,).

    Broadcasts over leading axes of ``a`` and ``b`` (shape (..., n)) → (..., m).
    """
    d = (b - a)[..., None, :]
    w = centres - a[..., None, :]
    dd = np.sum(d * d, axis=-1)
    t = np.clip(np.sum(w * d, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    closest = a[..., None, :] + t[..., None] * d
    out: Array = np.linalg.norm(centres - closest, axis=-1) - radii
    return out


class _Scene:
    """The inflated balls, the workspace bound and the collision tests shared by both graphs."""

    def __init__(
        self,
        balls: Sequence[Ball],
        clearance: float,
        workspace_radius: float | None,
        start: Array,
        goal: Array,
        goal_radius: float,
        start_radius: float = 0.0,
    ) -> None:
        n = start.shape[0]
        self.c = np.array([b.center for b in balls], dtype=float).reshape(-1, n)
        self.r = np.array([b.radius for b in balls], dtype=float)
        self.R = self.r + clearance
        self.ws = math.inf if workspace_radius is None else workspace_radius - clearance
        self.start, self.goal, self.goal_radius = start, goal, goal_radius
        self.start_radius = start_radius
        # the start's own (relaxed) inflation: never more than half its clearance from each set
        cl0 = np.linalg.norm(self.c - start, axis=1) - self.r
        self.R_start = self.r + np.minimum(clearance, np.maximum(0.5 * cl0, 0.0))

    def point_free(self, p: Array) -> Array:
        """Mask of points (k, n) outside every inflated ball and inside the shrunk workspace."""
        if self.c.shape[0]:
            inside = np.any(np.linalg.norm(p[:, None, :] - self.c, axis=-1) < self.R * (1 - _TOL), axis=1)
        else:
            inside = np.zeros(p.shape[0], dtype=bool)
        free: Array = ~inside & (np.linalg.norm(p, axis=1) <= self.ws * (1 + _TOL))
        return free

    def visible(
        self, a: Array, b: Array, radii: Array | None = None, to_goal: bool = False, from_start: bool = False
    ) -> Array:
        """Mask of segments a[k] → b[k] (shape (k, n)) clear of the inflated balls.

        ``to_goal``: the part within ``goal_radius`` of b (the goal) is not checked; ``from_start``:
        nor the part within ``start_radius`` of a (the start).
        """
        if not self.c.shape[0] or a.shape[0] == 0:
            return np.ones(a.shape[0], dtype=bool)
        if from_start and self.start_radius > 0:
            d = b - a
            length = np.linalg.norm(d, axis=1)
            skip = np.clip(self.start_radius / np.where(length > 0, length, 1.0), 0.0, 1.0)
            a = a + skip[:, None] * d
        if to_goal and self.goal_radius > 0:
            d = b - a
            length = np.linalg.norm(d, axis=1)
            keep = np.clip(1.0 - self.goal_radius / np.where(length > 0, length, 1.0), 0.0, 1.0)
            b = a + keep[:, None] * d
        ok = np.ones(a.shape[0], dtype=bool)
        rr = self.R if radii is None else radii
        for lo in range(0, a.shape[0], 4096):
            cl = segment_clearance(a[lo : lo + 4096], b[lo : lo + 4096], self.c, rr)
            ok[lo : lo + 4096] = np.all(cl >= -_TOL * (1.0 + rr), axis=1)
        return ok


def _dijkstra(n_nodes: int, adj: list[list[tuple[int, float, int]]], src: int, dst: int) -> list[int] | None:
    """Shortest path by Dijkstra with a binary heap; returns the list of edge ids, or None."""
    dist = [math.inf] * n_nodes
    back: list[tuple[int, int] | None] = [None] * n_nodes
    dist[src] = 0.0
    heap = [(0.0, src)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        if u == dst:
            break
        for v, w, eid in adj[u]:
            nd = d + w
            if nd < dist[v]:
                dist[v] = nd
                back[v] = (u, eid)
                heapq.heappush(heap, (nd, v))
    if not math.isfinite(dist[dst]):
        return None
    edges: list[int] = []
    v = dst
    while v != src:
        step = back[v]
        assert step is not None
        v, eid = step
        edges.append(eid)
    return edges[::-1]


def route(
    start: Sequence[float],
    goal: Sequence[float],
    balls: Sequence[Ball],
    *,
    clearance: float,
    workspace_radius: float | None = None,
    goal_radius: float = 0.0,
    start_radius: float = 0.0,
    samples: int = 96,
) -> Route:
    """A shortest collision-free route from ``start`` to ``goal`` around ``balls`` inflated by ``clearance``.

    Parameters
    ----------
    start, goal : points of ℝⁿ
    balls : the sets to stay out of (obstacles and the regions avoided at once)
    clearance : float > 0, how far from every set (and from the workspace boundary) the route stays
    workspace_radius : the workspace ball's radius, or None for ℝⁿ
    goal_radius : the goal is a ball of this radius (a region): its inside is not checked
    start_radius : likewise for the start (a lower bound from anywhere in a region: the route
        length less both radii)
    samples : points per sphere for the n ≥ 3 visibility graph

    Raises
    ------
    RouteError
        When the start or the goal is enclosed (no route exists in the graph).
    """
    if not clearance > 0.0:
        raise ValueError(f"clearance = {clearance:g} must be > 0 (the polyline keeps half of it)")
    s = np.asarray(start, dtype=float)
    g = np.asarray(goal, dtype=float)
    if s.shape != g.shape or s.ndim != 1 or s.shape[0] < 2:
        raise ValueError("start and goal must be points of the same dimension n ≥ 2")
    scene = _Scene(balls, clearance, workspace_radius, s, g, goal_radius, start_radius)
    if np.linalg.norm(g - s) <= goal_radius + start_radius:
        return Route((tuple(s.tolist()), tuple(g.tolist())), float(np.linalg.norm(g - s)), "direct")
    direct = scene.visible(s[None], g[None], scene.R_start, to_goal=True, from_start=True)[0]
    if direct:
        return Route((tuple(s.tolist()), tuple(g.tolist())), float(np.linalg.norm(g - s)), "direct")
    if s.shape[0] == 2:
        return _tangent_route(scene, clearance)
    return _sampled_route(scene, samples, clearance)


# -- 2-D: the tangent graph ----------------------------------------------------------------------


def _tangent_angles(p: Array, c: Array, radius: float) -> list[float]:
    """Angles (around c) of the two tangent points from p to the circle (c, radius); [] if p is inside."""
    d = p - c
    dist = float(np.hypot(d[0], d[1]))
    if dist <= radius * (1 + _TOL):
        return []
    base = math.atan2(d[1], d[0])
    half = math.acos(radius / dist)
    return [base + half, base - half]


def _bitangents(c1: Array, r1: float, c2: Array, r2: float) -> list[tuple[float, float]]:
    """Angles (θ1 on circle 1, θ2 on circle 2) of the up to four common tangents' contact points."""
    d = c2 - c1
    dist = float(np.hypot(d[0], d[1]))
    if dist == 0.0:
        return []
    v = d / dist
    out: list[tuple[float, float]] = []
    for r2s in (r2, -r2):  # outer tangents, then inner tangents
        k = (r1 - r2s) / dist
        if k * k > 1.0:
            continue
        h = math.sqrt(max(0.0, 1.0 - k * k))
        for sign in (1.0, -1.0):
            n = np.array([v[0] * k - sign * h * v[1], v[1] * k + sign * h * v[0]])
            t1 = math.atan2(n[1], n[0])
            t2 = t1 if r2s > 0 else t1 + math.pi
            out.append((t1, t2))
    return out


def _arc_blocked(i: int, a: float, sweep: float, scene: _Scene) -> bool:
    """Whether the arc of circle i from angle a over ``sweep`` (> 0, counter-clockwise) meets another
    inflated circle or the workspace boundary (the end points are known to be free)."""
    ci, Ri = scene.c[i], float(scene.R[i])
    blockers: list[tuple[Array, float, bool]] = [
        (scene.c[j], float(scene.R[j]), False) for j in range(len(scene.R)) if j != i
    ]
    if math.isfinite(scene.ws):
        blockers.append((np.zeros(2), scene.ws, True))
    for cj, Rj, outer in blockers:
        d = cj - ci
        dist = float(np.hypot(d[0], d[1]))
        if dist == 0.0:
            continue
        if not outer and dist >= Ri + Rj:
            continue
        x = (dist * dist + Ri * Ri - Rj * Rj) / (2 * dist)
        if abs(x) >= Ri:
            continue
        base = math.atan2(d[1], d[0])
        half = math.acos(x / Ri)
        for ang in (base + half, base - half):
            rel = (ang - a) % (2 * math.pi)
            if 1e-12 < rel < sweep - 1e-12:
                return True
    # the midpoint guards against an arc wholly inside another circle (no crossing on it)
    mid = ci + Ri * np.array([math.cos(a + sweep / 2), math.sin(a + sweep / 2)])
    return not bool(scene.point_free(mid[None])[0])


def _tangent_route(scene: _Scene, clearance: float) -> Route:
    m = len(scene.R)
    nodes: list[Array] = [scene.start, scene.goal]
    on_circle: list[int] = [-1, -1]
    angle: list[float] = [0.0, 0.0]
    edges: list[tuple[int, int, float, str, int]] = []  # (u, v, length, kind, circle)

    def add_node(i: int, th: float) -> int:
        p = scene.c[i] + scene.R[i] * np.array([math.cos(th), math.sin(th)])
        nodes.append(p)
        on_circle.append(i)
        angle.append(th)
        return len(nodes) - 1

    candidates: list[tuple[int, int, bool]] = []  # node pairs to connect by a segment; to_goal flag
    # tangents from the start (relaxed) and the goal
    for i in range(m):
        for th in _tangent_angles(scene.start, scene.c[i], float(scene.R[i])):
            candidates.append((0, add_node(i, th), False))
        for th in _tangent_angles(scene.goal, scene.c[i], float(scene.R[i])):
            candidates.append((add_node(i, th), 1, True))
    for i in range(m):
        for j in range(i + 1, m):
            for t1, t2 in _bitangents(scene.c[i], float(scene.R[i]), scene.c[j], float(scene.R[j])):
                candidates.append((add_node(i, t1), add_node(j, t2), False))
    pts = np.array(nodes)
    free = scene.point_free(pts)
    free[0] = free[1] = True
    # a goal inside an inflated set (a region next to an obstacle) is joined to every tangent node
    # whose segment reaches its ball from free space; likewise a start inside an inflation
    goal_inside = not _tangent_angles_ok(scene.goal, scene)
    start_inside = not _tangent_angles_ok(scene.start, scene)
    if goal_inside or start_inside:
        for k in range(2, len(nodes)):
            if goal_inside:
                candidates.append((k, 1, True))
            if start_inside:
                candidates.append((0, k, False))
    cand = [(u, v, tg) for u, v, tg in candidates if free[u] and free[v]]
    if cand:
        a = pts[[u for u, _, _ in cand]]
        b = pts[[v for _, v, _ in cand]]
        to_goal = np.array([tg for *_, tg in cand])
        from_start = np.array([u == 0 for u, _, _ in cand])
        ok = np.zeros(len(cand), dtype=bool)
        for mask, radii, fs in ((from_start, scene.R_start, True), (~from_start, scene.R, False)):
            for tg in (True, False):
                sel = mask & (to_goal == tg)
                if np.any(sel):
                    ok[sel] = scene.visible(a[sel], b[sel], radii, to_goal=tg, from_start=fs)
        for (u, v, _), good in zip(cand, ok, strict=True):
            if good:
                edges.append((u, v, float(np.linalg.norm(pts[v] - pts[u])), "segment", -1))
    # arcs between angularly consecutive free nodes on each circle
    for i in range(m):
        ks = [k for k in range(2, len(nodes)) if on_circle[k] == i and free[k]]
        if len(ks) < 2:
            continue
        ks.sort(key=lambda k: angle[k] % (2 * math.pi))
        for idx, k in enumerate(ks):
            nxt = ks[(idx + 1) % len(ks)]
            a0 = angle[k] % (2 * math.pi)
            sweep = (angle[nxt] % (2 * math.pi) - a0) % (2 * math.pi)
            if len(ks) == 2 and idx == 1 and sweep == 0.0:
                continue
            if sweep <= 1e-12:
                edges.append((k, nxt, 0.0, "arc", i))
                continue
            if not _arc_blocked(i, a0, sweep, scene):
                edges.append((k, nxt, float(scene.R[i]) * sweep, "arc", i))
    adj: list[list[tuple[int, float, int]]] = [[] for _ in nodes]
    for eid, (u, v, w, _, _) in enumerate(edges):
        adj[u].append((v, w, eid))
        adj[v].append((u, w, eid))
    path = _dijkstra(len(nodes), adj, 0, 1)
    if path is None:
        raise RouteError(_no_route_text(scene))
    # walk the path, turning arcs into inscribed chords (sagitta ≤ clearance/4)
    out: list[Array] = [scene.start]
    here = 0
    length = 0.0
    for eid in path:
        u, v, w, kind, i = edges[eid]
        there = v if u == here else u
        length += w
        if kind == "arc" and w > 0:
            Ri = float(scene.R[i])
            a0 = angle[here]
            sweep = w / Ri if here == u else -w / Ri  # stored counter-clockwise from u to v
            max_step = 2 * math.acos(max(-1.0, 1.0 - clearance / (2 * Ri)))
            k = max(1, math.ceil(abs(sweep) / max(max_step, 1e-3)))
            for j in range(1, k):
                th = a0 + sweep * j / k
                out.append(scene.c[i] + Ri * np.array([math.cos(th), math.sin(th)]))
        out.append(pts[there])
        here = there
    return Route(_pull(scene, out, 0.5 * clearance), length, "tangent graph")


def _tangent_angles_ok(p: Array, scene: _Scene) -> bool:
    """Whether p lies outside every inflated circle (so its tangent segments cover its free directions)."""
    if not len(scene.R):
        return True
    return bool(np.all(np.linalg.norm(scene.c - p, axis=1) > scene.R * (1 + _TOL)))


# -- n ≥ 3: a visibility graph over sampled sphere points --------------------------------------


def _fibonacci_sphere(n_dim: int, count: int) -> Array:
    """``count`` roughly uniform unit vectors: a Fibonacci lattice in 3-D, a seeded sample otherwise."""
    if n_dim == 3:
        k = np.arange(count) + 0.5
        z = 1 - 2 * k / count
        phi = math.pi * (1 + math.sqrt(5)) * k
        rho = np.sqrt(1 - z * z)
        return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)
    rng = np.random.default_rng(0)
    v = rng.normal(size=(count, n_dim))
    unit: Array = v / np.linalg.norm(v, axis=1, keepdims=True)
    return unit


def _sampled_route(scene: _Scene, samples: int, clearance: float) -> Route:
    n = scene.start.shape[0]
    dirs = _fibonacci_sphere(n, samples)
    # neighbouring samples are about √(4π/N) apart (3-D); a chord between them then clears the
    # inflated sphere when the samples sit at R / cos(spacing) (twice the typical half-angle)
    spacing = min(1.2, 2.0 * math.sqrt(4 * math.pi / samples))
    lift = 1.0 / math.cos(spacing / 2)
    pieces = [scene.start[None], scene.goal[None]]
    for i in range(len(scene.R)):
        pieces.append(scene.c[i] + scene.R[i] * lift * dirs)
    pts = np.vstack(pieces)
    free = scene.point_free(pts)
    free[:2] = True
    idx = np.flatnonzero(free)
    pts = pts[idx]
    k = len(pts)
    iu, ju = np.triu_indices(k, 1)
    ok = np.zeros(len(iu), dtype=bool)
    from_start = iu == 0
    to_goal = ju == 1
    plain = ~from_start & ~to_goal
    ok[plain] = scene.visible(pts[iu[plain]], pts[ju[plain]])
    sg = from_start & ~to_goal
    ok[sg] = scene.visible(pts[iu[sg]], pts[ju[sg]], scene.R_start, from_start=True)
    # edges into the goal: from the goal's side (b is the goal) with its ball unchecked
    tg = to_goal & ~from_start
    ok[tg] = scene.visible(pts[iu[tg]], pts[ju[tg]], to_goal=True)
    both = from_start & to_goal
    ok[both] = scene.visible(pts[iu[both]], pts[ju[both]], scene.R_start, to_goal=True, from_start=True)
    adj: list[list[tuple[int, float, int]]] = [[] for _ in range(k)]
    w = np.linalg.norm(pts[ju] - pts[iu], axis=1)
    for e in np.flatnonzero(ok).tolist():
        u, v, ww = int(iu[e]), int(ju[e]), float(w[e])
        # goal edges are directed (the goal is entered, never left)
        if v == 1:
            adj[u].append((v, ww, e))
            continue
        adj[u].append((v, ww, e))
        adj[v].append((u, ww, e))
    path = _dijkstra(k, adj, 0, 1)
    if path is None:
        raise RouteError(_no_route_text(scene))
    out = [scene.start]
    here = 0
    length = 0.0
    for eid in path:
        u, v = int(iu[eid]), int(ju[eid])
        there = v if u == here else u
        length += float(w[eid])
        out.append(pts[there])
        here = there
    return Route(
        _pull(scene, out, 0.5 * clearance), length, f"visibility graph ({samples} samples per sphere)"
    )


def _pull(scene: _Scene, points: list[Array], keep: float) -> tuple[tuple[float, ...], ...]:
    """Drop vertices while the shortcut stays ``keep`` clear of every set (string pulling).

    The first segment keeps the start's relaxed inflation, the last one leaves the goal ball
    unchecked, as in the search; interior shortcuts must clear ``keep``.
    """
    pts = _dedupe(points)
    arr = [np.asarray(p) for p in pts]
    radii = np.minimum(scene.R, scene.r + keep)
    out = [arr[0]]
    i = 0
    last = len(arr) - 1
    while i < last:
        j = last
        while j > i + 1:
            rr = np.minimum(radii, scene.R_start) if i == 0 else radii
            if scene.visible(arr[i][None], arr[j][None], rr, to_goal=j == last, from_start=i == 0)[0]:
                break
            j -= 1
        out.append(arr[j])
        i = j
    return tuple(tuple(float(v) for v in p) for p in out)


def _dedupe(points: list[Array]) -> tuple[tuple[float, ...], ...]:
    out: list[Array] = [points[0]]
    for p in points[1:]:
        if float(np.linalg.norm(p - out[-1])) > 1e-12:
            out.append(p)
    if len(out) == 1:
        out.append(points[-1])
    return tuple(tuple(float(v) for v in p) for p in out)


def _no_route_text(scene: _Scene) -> str:
    g = scene.goal.tolist()
    s = scene.start.tolist()
    return (
        f"no collision-free route from {np.round(s, 4).tolist()} to {np.round(g, 4).tolist()}: "
        "the avoided sets, inflated by the clearance, enclose the goal or the start"
    )
