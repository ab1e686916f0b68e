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

import functools
import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mitlnav.errors import MitlError
from mitlnav.world.model import Ball

__all__ = ["Route", "RouteError", "route", "segment_clearance", "SetGraph"]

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
    dd = np.einsum("...j,...j->...", d, d)
    t = np.einsum("...j,...j->...", w, d) / np.where(dd > 0, dd, 1.0)
    np.clip(t, 0.0, 1.0, out=t)
    off = w - t[..., None] * d
    out: Array = np.sqrt(np.einsum("...j,...j->...", off, off)) - radii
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
    cache: bool = True,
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
    cache : search the graph of the sets kept per (sets, clearance, workspace) and its shortest-path
        tree toward the goal kept per goal (:class:`SetGraph`): a query then costs the start's own
        edges; ``False`` builds the whole graph for this query (the same route, the test oracle)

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
    if not cache:
        if s.shape[0] == 2:
            return _tangent_route(scene, clearance)
        return _sampled_route(scene, samples, clearance)
    key = tuple((tuple(float(v) for v in b.center), float(b.radius)) for b in balls)
    graph = _graph(
        key, float(clearance), None if workspace_radius is None else float(workspace_radius), samples
    )
    return graph.route(scene, graph.toward(tuple(float(v) for v in g), float(goal_radius)))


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
    for cj, Rj, outer in _blockers(scene, i):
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
    edges: list[_TangentEdge] = []

    def add_node(i: int, th: float) -> int:
        p = scene.c[i] + scene.R[i] * np.array([math.cos(th), math.sin(th)])
        nodes.append(p)
        on_circle.append(i)
        angle.append(th)
        return len(nodes) - 1

    candidates: list[tuple[int, int, bool]] = []  # node pairs to connect by a segment; to_goal flag
    start_nodes: list[int] = []
    # tangents from the start (relaxed) and the goal
    for i in range(m):
        for th in _tangent_angles(scene.start, scene.c[i], float(scene.R[i])):
            start_nodes.append(add_node(i, th))
            candidates.append((0, start_nodes[-1], False))
        for th in _tangent_angles(scene.goal, scene.c[i], float(scene.R[i])):
            candidates.append((add_node(i, th), 1, True))
    for i in range(m):
        for j in range(i + 1, m):
            for t1, t2 in _bitangents(scene.c[i], float(scene.R[i]), scene.c[j], float(scene.R[j])):
                candidates.append((add_node(i, t1), add_node(j, t2), False))
    pts = np.array(nodes)
    free = scene.point_free(pts)
    free[0] = free[1] = True
    # a tangent point of the start that the start cannot see is not a node (it would only be an
    # arbitrary point of its circle; SetGraph keeps the same graph)
    seen = np.array([k for k in start_nodes if free[k]], dtype=np.int64)
    if seen.size:
        starts = np.repeat(scene.start[None], seen.size, axis=0)
        sees = np.asarray(scene.visible(starts, pts[seen], scene.R_start, from_start=True), dtype=bool)
        free[seen[~sees]] = False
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
    edges += _arc_edges(scene, on_circle, angle, free)
    adj: list[list[tuple[int, float, int]]] = [[] for _ in nodes]
    for eid, (u, v, w, _, _) in enumerate(edges):
        adj[u].append((v, w, eid))
        adj[v].append((u, w, eid))
    path = _dijkstra(len(nodes), adj, 0, 1)
    if path is None:
        raise RouteError(_no_route_text(scene))
    out, length = _path_points(scene, path, edges, angle, pts, clearance)
    return Route(_pull(scene, out, 0.5 * clearance), length, "tangent graph")


_TangentEdge = tuple[int, int, float, str, int]
"""An edge of the tangent graph: (u, v, length, ``"segment"`` or ``"arc"``, the arc's circle or −1)."""


def _arc_edges(scene: _Scene, on_circle: list[int], angle: list[float], free: Array) -> list[_TangentEdge]:
    """The arcs between angularly consecutive free nodes of each circle that no other set blocks
    (stored counter-clockwise from u to v)."""
    edges: list[_TangentEdge] = []
    for i in range(len(scene.R)):
        ks = [k for k in range(2, len(on_circle)) if on_circle[k] == i and free[k]]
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
    return edges


def _path_points(
    scene: _Scene,
    path: list[int],
    edges: list[_TangentEdge],
    angle: list[float],
    pts: Array,
    clearance: float,
) -> tuple[list[Array], float]:
    """The shortest path's points from the start, each arc turned into inscribed chords (sagitta ≤
    clearance/4), and its length."""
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
    return out, length


def _blockers(scene: _Scene, i: int) -> list[tuple[Array, float, bool]]:
    """What can cut circle i: every other inflated circle (centre, radius, False) and the shrunk
    workspace boundary (the origin, its radius, True) when it is finite."""
    out: list[tuple[Array, float, bool]] = [
        (scene.c[j], float(scene.R[j]), False) for j in range(len(scene.R)) if j != i
    ]
    if math.isfinite(scene.ws):
        out.append((np.zeros(2), scene.ws, True))
    return out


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
    to_goal = (ju == 1) | (iu == 1)  # index 1 is the goal: (0, 1), or (1, v) for a sample v
    plain = ~from_start & ~to_goal
    ok[plain] = scene.visible(pts[iu[plain]], pts[ju[plain]])
    sg = from_start & ~to_goal
    ok[sg] = scene.visible(pts[iu[sg]], pts[ju[sg]], scene.R_start, from_start=True)
    # edges into the goal: from a sample (a) to the goal (b) with the goal's ball unchecked
    tg = to_goal & ~from_start
    ok[tg] = scene.visible(pts[ju[tg]], pts[iu[tg]], to_goal=True)
    both = from_start & to_goal
    ok[both] = scene.visible(pts[iu[both]], pts[ju[both]], scene.R_start, to_goal=True, from_start=True)
    adj: list[list[tuple[int, float, int]]] = [[] for _ in range(k)]
    w = np.linalg.norm(pts[ju] - pts[iu], axis=1)
    for e in np.flatnonzero(ok).tolist():
        u, v, ww = int(iu[e]), int(ju[e]), float(w[e])
        # goal edges are directed (the goal is entered, never left)
        if v == 1 or u == 1:
            adj[v if u == 1 else u].append((1, ww, e))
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

    From each kept vertex the farthest later vertex it sees is kept next (all of them tested at
    once). The first segment keeps the start's relaxed inflation, the last one leaves the goal ball
    unchecked, as in the search; interior shortcuts must clear ``keep``.
    """
    pts = _dedupe(points)
    arr = np.asarray(pts, dtype=float)
    radii = np.minimum(scene.R, scene.r + keep)
    out = [arr[0]]
    i = 0
    last = len(arr) - 1
    while i < last:
        j = i + 1
        if last > i + 1:
            rr = np.minimum(radii, scene.R_start) if i == 0 else radii
            a = np.repeat(arr[i][None], last - i - 1, axis=0)
            far = scene.visible(arr[i : i + 1], arr[last : last + 1], rr, to_goal=True, from_start=i == 0)[0]
            if far:
                j = last
            else:
                seen = (
                    np.flatnonzero(scene.visible(a[:-1], arr[i + 2 : last], rr, from_start=i == 0))
                    if last > i + 2
                    else np.zeros(0, dtype=np.int64)
                )
                if seen.size:
                    j = i + 2 + int(seen[-1])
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


# -- the graph of the sets, kept per world: a query adds only the start's edges -------------------
#
# The shortest route's graph has three parts: what joins the sets to each other (2-D: the
# bitangents of every pair of inflated circles and the free arcs between their contact points;
# n ≥ 3: the visible pairs of points sampled on the spheres), what joins the goal to them, and what
# joins the start to them. Only the last depends on the start. A SetGraph keeps the first, a
# GoalTree per goal the second together with the shortest distance from every node to the goal
# (Dijkstra run once, from the goal), and a query adds the start's edges and takes the best of
# (start → node) + (node → goal), or a path through the start's and the goal's own points only.
# The graph is the same as the one-shot search's (:func:`_tangent_route`, :func:`_sampled_route`),
# so is the route's length; ``tests/test_route.py`` holds one to the other.

#: An edge of the graph: a segment, or an arc of circle ``circle`` swept by ``sweep`` radians from
#: its first node (counter-clockwise when positive).
_Edge = tuple[str, int, float]


@dataclass
class GoalTree:
    """Shortest paths from every node of a :class:`SetGraph` (and the goal's own tangent points,
    appended after its nodes) to one goal ball: the distance ``dist[k]`` and the next node ``step[k]``
    (``len(pts)``: the goal itself)."""

    goal: Array
    goal_radius: float
    pts: Array
    on_circle: list[int]
    angle: list[float]
    dist: Array
    step: list[int]
    edges: dict[tuple[int, int], _Edge]
    inside: bool
    by_circle: dict[int, list[int]] = field(default_factory=dict)


@dataclass
class SetGraph:
    """The part of the route graph that depends only on the sets (see the comment above): the inflated
    balls, the nodes (2-D: free bitangent contact points, with their circle and angle; n ≥ 3: free
    sphere samples), the edges between them, and in 2-D each circle's crossing angles (where another
    inflated circle or the workspace boundary cuts it) and its nodes by angle."""

    balls: tuple[Ball, ...]
    clearance: float
    workspace_radius: float | None
    samples: int
    n: int
    c: Array
    R: Array
    pts: Array
    on_circle: list[int]
    angle: list[float]
    adj: list[list[tuple[int, float]]]
    edges: dict[tuple[int, int], _Edge]
    crossings: list[Array]
    by_circle: list[tuple[Array, Array]]
    trees: dict[tuple[tuple[float, ...], float], GoalTree] = field(default_factory=dict)

    def scene(self, start: Array, goal: Array, goal_radius: float, start_radius: float = 0.0) -> _Scene:
        return _Scene(
            self.balls, self.clearance, self.workspace_radius, start, goal, goal_radius, start_radius
        )

    # -- arcs on a circle (2-D) --------------------------------------------------------------------
    def free_arc(self, i: int, a: float, sweep: float) -> bool:
        """Whether the arc of circle i from angle a over the signed ``sweep`` crosses no other set (its
        end points are free, so a crossing strictly inside is what blocks it)."""
        cr = self.crossings[i]
        if not cr.size or abs(sweep) <= 1e-12:
            return True
        lo, width = (a, sweep) if sweep > 0 else (a + sweep, -sweep)
        rel = (cr - lo) % (2 * math.pi)
        return not bool(np.any((rel > 1e-12) & (rel < width - 1e-12)))

    def _empty_between(self, i: int, a: float, sweep: float) -> bool:
        """Whether no graph node of circle i lies strictly inside the arc from a over ``sweep``."""
        angles, _ = self.by_circle[i]
        if not angles.size:
            return True
        lo, width = (a, sweep) if sweep > 0 else (a + sweep, -sweep)
        rel = (angles - lo) % (2 * math.pi)
        return not bool(np.any((rel > 1e-12) & (rel < width - 1e-12)))

    def neighbours(self, i: int, th: float) -> list[tuple[int, float, float]]:
        """A free point of circle i at angle th: the graph nodes of that circle next to it either way,
        as (node, arc length, signed sweep from th), over free arcs only."""
        angles, nodes = self.by_circle[i]
        if not angles.size:
            return []
        a = th % (2 * math.pi)
        k = int(np.searchsorted(angles, a))
        after, before = k % angles.size, (k - 1) % angles.size
        out = []
        for j, ccw in ((after, True), (before, False)):
            sweep = (
                (float(angles[j]) - a) % (2 * math.pi) if ccw else -((a - float(angles[j])) % (2 * math.pi))
            )
            if self.free_arc(i, a, sweep):
                out.append((int(nodes[j]), float(self.R[i]) * abs(sweep), sweep))
        return out

    def chords(self, out: list[Array], i: int, a0: float, sweep: float) -> None:
        """Append the interior points of inscribed chords along circle i from a0 over ``sweep``
        (sagitta at most a quarter of the clearance)."""
        Ri = float(self.R[i])
        max_step = 2 * math.acos(max(-1.0, 1.0 - self.clearance / (2 * Ri)))
        k = max(1, math.ceil(abs(sweep) / max(max_step, 1e-3)))
        for j in range(1, k):
            th = a0 + sweep * j / k
            out.append(self.c[i] + Ri * np.array([math.cos(th), math.sin(th)]))

    # -- the end points' edges ---------------------------------------------------------------------
    def tangents(
        self, scene: _Scene, p: Array, radii: Array, into_goal: bool
    ) -> tuple[Array, list[int], list[float], Array]:
        """2-D: p's free tangent points on every inflated circle, and which of them are joined to p by a
        visible segment (the start's relaxed inflation ``radii``; the goal's ball unchecked
        ``into_goal``). The others are still nodes of the graph: arcs reach them."""
        pts: list[Array] = []
        circ: list[int] = []
        ang: list[float] = []
        for i in range(len(self.R)):
            for th in _tangent_angles(p, self.c[i], float(self.R[i])):
                pts.append(self.c[i] + self.R[i] * np.array([math.cos(th), math.sin(th)]))
                circ.append(i)
                ang.append(th)
        if not pts:
            return np.zeros((0, self.n)), [], [], np.zeros(0, dtype=bool)
        q = np.array(pts)
        free = scene.point_free(q)
        keep = np.flatnonzero(free).tolist()
        q = q[keep]
        seen = self.seen(scene, p, q, radii, into_goal)
        return q, [circ[k] for k in keep], [ang[k] for k in keep], seen

    def seen(self, scene: _Scene, p: Array, targets: Array, radii: Array, into_goal: bool) -> Array:
        """Mask of the ``targets`` joined to p by a visible segment (p → target, or target → goal)."""
        if not targets.shape[0]:
            return np.zeros(0, dtype=bool)
        a = np.repeat(p[None], targets.shape[0], axis=0)
        if into_goal:
            return scene.visible(targets, a, radii, to_goal=True)
        return scene.visible(a, targets, radii, from_start=True)

    # -- the tree toward a goal, and a query -----------------------------------------------------------
    def toward(self, goal: tuple[float, ...], goal_radius: float) -> GoalTree:
        """The shortest-path tree toward ``goal`` (a ball of ``goal_radius``), built on first use."""
        key = (goal, goal_radius)
        tree = self.trees.get(key)
        if tree is None:
            tree = self.trees[key] = self._tree(np.asarray(goal, dtype=float), goal_radius)
        return tree

    def _tree(self, g: Array, goal_radius: float) -> GoalTree:
        scene = self.scene(g, g, goal_radius)
        k0 = self.pts.shape[0]
        inside = self.n != 2 or not _tangent_angles_ok(g, scene)
        if self.n == 2:
            q, circ, ang, sees = self.tangents(scene, g, scene.R, True)
        else:
            q, circ, ang, sees = np.zeros((0, self.n)), [], [], np.zeros(0, dtype=bool)
        pts = np.vstack([self.pts, q])
        goal_node = len(pts)
        adj = [list(e) for e in self.adj] + [[] for _ in range(len(q) + 1)]
        edges = dict(self.edges)
        for j in range(len(q)):
            u = k0 + j
            if sees[j]:
                adj[u].append((goal_node, float(np.linalg.norm(g - q[j]))))
                edges[(u, goal_node)] = ("segment", -1, 0.0)
            for nb, w, sweep in self.neighbours(circ[j], ang[j]):
                adj[u].append((nb, w))
                adj[nb].append((u, w))
                edges[(u, nb)] = ("arc", circ[j], sweep)
                edges[(nb, u)] = ("arc", circ[j], -sweep)
        if inside:  # every node whose segment reaches the goal's ball from free space
            ok = self.seen(scene, g, self.pts, scene.R, True)
            for nb in np.flatnonzero(ok).tolist():
                adj[nb].append((goal_node, float(np.linalg.norm(g - self.pts[nb]))))
                edges[(nb, goal_node)] = ("segment", -1, 0.0)
        into: list[list[tuple[int, float]]] = [[] for _ in range(goal_node + 1)]
        for u, es in enumerate(adj):
            for v, w in es:
                into[v].append((u, w))
        dist = [math.inf] * (goal_node + 1)
        step = [-1] * (goal_node + 1)
        dist[goal_node] = 0.0
        heap = [(0.0, goal_node)]
        while heap:
            d, v = heapq.heappop(heap)
            if d > dist[v]:
                continue
            for u, w in into[v]:
                if d + w < dist[u]:
                    dist[u], step[u] = d + w, v
                    heapq.heappush(heap, (d + w, u))
        by_circle: dict[int, list[int]] = {}
        for j, ci in enumerate(circ):
            by_circle.setdefault(ci, []).append(k0 + j)
        return GoalTree(
            g,
            goal_radius,
            pts,
            self.on_circle + circ,
            self.angle + ang,
            np.array(dist[:goal_node]),
            step,
            edges,
            inside,
            by_circle,
        )

    def route(self, scene: _Scene, tree: GoalTree) -> Route:
        """The shortest route from ``scene.start`` to the tree's goal through the graph."""
        s = scene.start
        goal_node = len(tree.pts)
        # the best way in: (length, the start's tangent point j or −1, the sweep of its arc, the tree node)
        best: tuple[float, int, float, int] = (math.inf, -1, 0.0, -1)
        inside = self.n != 2 or not _tangent_angles_ok(s, scene)
        q = np.zeros((0, self.n))
        circ: list[int] = []
        ang: list[float] = []
        if self.n == 2:  # the start's tangent points (on the circles it is outside of)
            q, circ, ang, sees = self.tangents(scene, s, scene.R_start, False)
            keep = np.flatnonzero(sees).tolist()
            q, circ, ang = q[keep], [circ[k] for k in keep], [ang[k] for k in keep]
            lead = np.linalg.norm(q - s, axis=1).tolist()
            to_goal = self.seen(scene, tree.goal, q, scene.R, True) if tree.inside else np.zeros(len(q), bool)
            for j in range(len(q)):
                for nb, w, sweep in self.neighbours(circ[j], ang[j]):
                    total = lead[j] + w + float(tree.dist[nb])
                    if total < best[0]:
                        best = (total, j, sweep, nb)
                for u in tree.by_circle.get(circ[j], ()):  # the goal's tangent points, no node between
                    for sweep in self._sweeps(ang[j], tree.angle[u]):
                        total = lead[j] + float(self.R[circ[j]]) * abs(sweep) + float(tree.dist[u])
                        if (
                            total < best[0]
                            and self.free_arc(circ[j], ang[j], sweep)
                            and self._empty_between(circ[j], ang[j], sweep)
                        ):
                            best = (total, j, sweep, u)
                if to_goal[j]:
                    total = lead[j] + float(np.linalg.norm(tree.goal - q[j]))
                    if total < best[0]:
                        best = (total, j, 0.0, goal_node)
        if inside:  # the start also joins every node (and every tangent point of the goal) it sees
            ok = self.seen(scene, s, tree.pts, scene.R_start, False)
            nodes = np.flatnonzero(ok)
            if nodes.size:
                totals = np.linalg.norm(tree.pts[nodes] - s, axis=1) + tree.dist[nodes]
                k = int(np.argmin(totals))
                if float(totals[k]) < best[0]:
                    best = (float(totals[k]), -1, 0.0, int(nodes[k]))
        length, j, sweep, node = best
        if not math.isfinite(length):
            raise RouteError(_no_route_text(scene))
        out: list[Array] = [s]
        if j >= 0:
            out.append(q[j])
            if node != goal_node:
                self.chords(out, circ[j], ang[j], sweep)
        while node != goal_node:
            out.append(tree.pts[node])
            nxt = tree.step[node]
            kind, circle, arc = tree.edges[(node, nxt)]
            if kind == "arc" and nxt != goal_node:
                self.chords(out, circle, tree.angle[node], arc)
            node = nxt
        out.append(tree.goal)
        method = "tangent graph" if self.n == 2 else f"visibility graph ({self.samples} samples per sphere)"
        return Route(_pull(scene, out, 0.5 * self.clearance), length, method)

    @staticmethod
    def _sweeps(a: float, b: float) -> tuple[float, float]:
        """The two signed sweeps from angle a to angle b (counter-clockwise, clockwise)."""
        ccw = (b - a) % (2 * math.pi)
        return ccw, ccw - 2 * math.pi


@functools.lru_cache(maxsize=64)
def _graph(
    balls: tuple[tuple[tuple[float, ...], float], ...], clearance: float, ws: float | None, samples: int
) -> SetGraph:
    """The graph of one family of sets, built once per process (a world's modes reuse theirs)."""
    found = tuple(Ball(c, r) for c, r in balls)
    n = len(balls[0][0])
    if n == 2:
        return _sets_2d(found, clearance, ws, samples)
    return _sets_nd(found, clearance, ws, samples)


def _sets_2d(balls: tuple[Ball, ...], clearance: float, ws: float | None, samples: int) -> SetGraph:
    """The tangent graph of the inflated circles: free bitangent contact points, the visible bitangent
    segments, and the free arcs between angularly consecutive nodes of each circle."""
    zero = np.zeros(2)
    scene = _Scene(balls, clearance, ws, zero, zero, 0.0)
    m = len(scene.R)
    pts: list[Array] = []
    on_circle: list[int] = []
    angle: list[float] = []
    pairs: list[tuple[int, int]] = []

    def node(i: int, th: float) -> int:
        pts.append(scene.c[i] + scene.R[i] * np.array([math.cos(th), math.sin(th)]))
        on_circle.append(i)
        angle.append(th % (2 * math.pi))
        return len(pts) - 1

    for i in range(m):
        for j in range(i + 1, m):
            for t1, t2 in _bitangents(scene.c[i], float(scene.R[i]), scene.c[j], float(scene.R[j])):
                pairs.append((node(i, t1), node(j, t2)))
    arr = np.array(pts).reshape(-1, 2)
    free = scene.point_free(arr) if len(arr) else np.zeros(0, dtype=bool)
    # renumber the free nodes
    keep = np.flatnonzero(free)
    new = {int(k): j for j, k in enumerate(keep.tolist())}
    adj: list[list[tuple[int, float]]] = [[] for _ in keep]
    edges: dict[tuple[int, int], _Edge] = {}
    cand = [(new[u], new[v]) for u, v in pairs if u in new and v in new]
    P = arr[keep]
    if cand:
        ok = scene.visible(P[[u for u, _ in cand]], P[[v for _, v in cand]])
        for (u, v), good in zip(cand, ok.tolist(), strict=True):
            if good:
                w = float(np.linalg.norm(P[v] - P[u]))
                adj[u].append((v, w))
                adj[v].append((u, w))
                edges[(u, v)] = edges[(v, u)] = ("segment", -1, 0.0)
    circ = [on_circle[k] for k in keep.tolist()]
    ang = [angle[k] for k in keep.tolist()]
    crossings = [_crossing_angles(i, scene) for i in range(m)]
    by_circle: list[tuple[Array, Array]] = []
    graph = SetGraph(
        balls, clearance, ws, samples, 2, scene.c, scene.R, P, circ, ang, adj, edges, crossings, []
    )
    for i in range(m):
        ks = [k for k in range(len(P)) if circ[k] == i]
        ks.sort(key=lambda k: ang[k])
        by_circle.append((np.array([ang[k] for k in ks], dtype=float), np.array(ks, dtype=np.int64)))
    graph.by_circle = by_circle
    for i in range(m):  # arcs between consecutive nodes of each circle
        angles, nodes = by_circle[i]
        if nodes.size < 2:
            continue
        for k in range(nodes.size):
            u, v = int(nodes[k]), int(nodes[(k + 1) % nodes.size])
            sweep = (float(angles[(k + 1) % nodes.size]) - float(angles[k])) % (2 * math.pi)
            if nodes.size == 2 and k == 1 and sweep == 0.0:
                continue
            if graph.free_arc(i, float(angles[k]), sweep):
                w = float(scene.R[i]) * sweep
                adj[u].append((v, w))
                adj[v].append((u, w))
                edges[(u, v)], edges[(v, u)] = ("arc", i, sweep), ("arc", i, -sweep)
    return graph


def _crossing_angles(i: int, scene: _Scene) -> Array:
    """The angles where another inflated circle or the shrunk workspace boundary cuts circle i, sorted."""
    ci, Ri = scene.c[i], float(scene.R[i])
    out: list[float] = []
    for cj, Rj, outer in _blockers(scene, i):
        d = cj - ci
        dist = float(np.hypot(d[0], d[1]))
        if dist == 0.0 or (not outer and dist >= Ri + Rj):
            continue
        x = (dist * dist + Ri * Ri - Rj * Rj) / (2 * dist)
        if abs(x) >= Ri:
            continue
        base = math.atan2(d[1], d[0])
        half = math.acos(x / Ri)
        out.extend(((base + half) % (2 * math.pi), (base - half) % (2 * math.pi)))
    return np.sort(np.array(out, dtype=float))


def _sets_nd(balls: tuple[Ball, ...], clearance: float, ws: float | None, samples: int) -> SetGraph:
    """n ≥ 3: the free sphere samples of :func:`_sampled_route` and their visible pairs."""
    n = len(balls[0].center)
    zero = np.zeros(n)
    scene = _Scene(balls, clearance, ws, zero, zero, 0.0)
    dirs = _fibonacci_sphere(n, samples)
    spacing = min(1.2, 2.0 * math.sqrt(4 * math.pi / samples))
    lift = 1.0 / math.cos(spacing / 2)
    pts = (
        np.vstack([scene.c[i] + scene.R[i] * lift * dirs for i in range(len(scene.R))])
        if len(scene.R)
        else np.zeros((0, n))
    )
    pts = pts[scene.point_free(pts)] if len(pts) else pts
    k = len(pts)
    adj: list[list[tuple[int, float]]] = [[] for _ in range(k)]
    edges: dict[tuple[int, int], _Edge] = {}
    if k > 1:
        iu, ju = np.triu_indices(k, 1)
        ok = scene.visible(pts[iu], pts[ju])
        w = np.linalg.norm(pts[ju] - pts[iu], axis=1)
        for e in np.flatnonzero(ok).tolist():
            u, v, ww = int(iu[e]), int(ju[e]), float(w[e])
            adj[u].append((v, ww))
            adj[v].append((u, ww))
            edges[(u, v)] = edges[(v, u)] = ("segment", -1, 0.0)
    return SetGraph(
        balls, clearance, ws, samples, n, scene.c, scene.R, pts, [-1] * k, [0.0] * k, adj, edges, [], []
    )
