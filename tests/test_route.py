"""Free-space routes (mitlnav.plan.route): exact in 2-D, sampled in 3-D, never inside an inflated set."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mitlnav.plan.route import RouteError, route, segment_clearance
from mitlnav.world.model import Ball


def _one_disc_length(s: np.ndarray, g: np.ndarray, R: float) -> float:
    """Shortest path around one disc of radius R at the origin: two tangents and the arc between."""
    ds, dg = float(np.linalg.norm(s)), float(np.linalg.norm(g))
    theta = math.acos(max(-1.0, min(1.0, float(s @ g) / (ds * dg))))
    arc = theta - math.acos(R / ds) - math.acos(R / dg)
    if arc <= 0:  # the segment misses the disc
        return float(np.linalg.norm(g - s))
    return math.sqrt(ds * ds - R * R) + math.sqrt(dg * dg - R * R) + R * arc


@settings(max_examples=60, deadline=None)
@given(
    r=st.floats(0.2, 3.0),
    clearance=st.floats(0.01, 0.5),
    ds=st.floats(1.2, 4.0),
    dg=st.floats(1.2, 4.0),
    a=st.floats(0.0, 2 * math.pi),
    b=st.floats(0.0, 2 * math.pi),
)
def test_one_disc_length_is_tangent_plus_arc(r, clearance, ds, dg, a, b):
    R = r + clearance
    s = R * ds * np.array([math.cos(a), math.sin(a)])
    g = R * dg * np.array([math.cos(b), math.sin(b)])
    got = route(s, g, [Ball((0.0, 0.0), r)], clearance=clearance)
    want = _one_disc_length(s, g, R)
    assert got.length == pytest.approx(want, rel=1e-9, abs=1e-9)
    assert got.polyline_length <= got.length + 1e-9  # chords are shorter than the arcs they replace
    assert got.points[0] == pytest.approx(tuple(s)) and got.points[-1] == pytest.approx(tuple(g))


def test_one_sphere_in_3d_bounds_the_exact_length():
    s, g = np.array([-5.0, 0.3, 0.0]), np.array([4.0, -0.2, 0.5])
    got = route(s, g, [Ball((0.0, 0.0, 0.0), 1.5)], clearance=0.1)
    # the shortest path lies in the plane of s, g and the centre: the 2-D formula is exact there
    want = _one_disc_length(s, g, 1.6)
    assert want <= got.length <= 1.06 * want
    assert got.method.startswith("visibility graph")


def _balls_2d(draw, n_dim: int):
    k = draw(st.integers(1, 7))
    out = []
    for _ in range(k):
        c = tuple(draw(st.floats(-6.0, 6.0)) for _ in range(n_dim))
        out.append(Ball(c, draw(st.floats(0.3, 2.0))))
    return out


@st.composite
def scenes(draw, n_dim: int = 2):
    balls = _balls_2d(draw, n_dim)
    clearance = draw(st.floats(0.01, 0.3))
    pts = []
    for _ in range(2):
        p = np.array([draw(st.floats(-9.0, 9.0)) for _ in range(n_dim)])
        pts.append(p)
    return balls, clearance, pts[0], pts[1]


def _outside(p: np.ndarray, balls, margin: float) -> bool:
    return np.linalg.norm(p) <= 12.0 - margin and all(
        np.linalg.norm(p - np.asarray(b.center)) > b.radius + margin for b in balls
    )


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(scenes(2))
def test_2d_routes_never_enter_an_inflated_set(scene):
    balls, clearance, s, g = scene
    if not (_outside(s, balls, clearance) and _outside(g, balls, clearance)):
        return
    try:
        r = route(s, g, balls, clearance=clearance, workspace_radius=12.0)
    except RouteError:
        return
    _assert_clear(r.points, balls, clearance)
    assert r.length >= float(np.linalg.norm(g - s)) - 1e-9


@settings(max_examples=25, deadline=None)
@given(scenes(3))
def test_3d_routes_never_enter_an_inflated_set(scene):
    balls, clearance, s, g = scene
    if not (_outside(s, balls, clearance) and _outside(g, balls, clearance)):
        return
    try:
        r = route(s, g, balls, clearance=clearance, workspace_radius=12.0, samples=60)
    except RouteError:
        return
    _assert_clear(r.points, balls, clearance)


def _assert_clear(points, balls, clearance: float) -> None:
    p = np.asarray(points)
    c = np.array([b.center for b in balls])
    radii = np.array([b.radius for b in balls])
    cl = segment_clearance(p[:-1], p[1:], c, radii)
    # chords of arcs keep half the clearance (the route's contract); every vertex is inside the workspace
    assert np.all(cl >= 0.5 * clearance - 1e-7)
    assert np.all(np.linalg.norm(p, axis=1) <= 12.0 - clearance + 1e-7)


def test_goal_region_overlapping_an_obstacle_is_reached_from_its_free_side():
    # B of the paper's world overlaps O1: its centre is 0.16 from O1, less than the clearance
    o1 = Ball((0.0, 5.0), 3.0)
    r = route((6.0, 8.0), (3.0, 4.0), [o1], clearance=0.3, goal_radius=1.99)
    p = np.asarray(r.points)
    seg = segment_clearance(p[:-1], p[1:], np.array([o1.center]), np.array([o1.radius]))
    assert np.all(seg[:-1] >= 0.15)
    # the last segment is clear until it enters the goal ball
    a, b = p[-2], p[-1]
    cut = b + (a - b) * 1.99 / np.linalg.norm(a - b)
    assert segment_clearance(a, cut, np.array([o1.center]), np.array([o1.radius]))[0] >= 0.15 - 1e-9


@pytest.mark.parametrize("n_dim", [2, 3])
def test_an_enclosed_goal_is_refused(n_dim):
    # a ring (2-D) / shell (3-D) of overlapping balls around the goal
    if n_dim == 2:
        ring = [Ball((3 * math.cos(a), 3 * math.sin(a)), 1.0) for a in np.linspace(0, 2 * math.pi, 12)]
        start, goal = (8.0, 0.0), (0.0, 0.0)
    else:
        ring = [Ball(tuple(3.0 * d), 1.4) for d in _shell_directions()]
        start, goal = (8.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    with pytest.raises(RouteError, match="enclose"):
        route(start, goal, ring, clearance=0.1, workspace_radius=15.0, samples=40)


def _shell_directions() -> np.ndarray:
    k = np.arange(40) + 0.5
    z = 1 - 2 * k / 40
    phi = math.pi * (1 + math.sqrt(5)) * k
    rho = np.sqrt(1 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def test_a_clear_segment_is_the_direct_route():
    r = route((0.0, 0.0), (5.0, 0.0), [Ball((2.0, 3.0), 1.0)], clearance=0.5)
    assert r.method == "direct" and r.via == () and r.length == pytest.approx(5.0)


def test_routes_stay_inside_the_workspace():
    # a wall of balls leaves a passage only along the workspace boundary, which the clearance closes
    wall = [Ball((0.0, y), 1.1) for y in np.arange(-8.0, 8.5, 2.0)]
    r = route((-5.0, 0.0), (5.0, 0.0), wall, clearance=0.1, workspace_radius=11.0)
    assert np.all(np.linalg.norm(np.asarray(r.points), axis=1) <= 10.9 + 1e-9)
    with pytest.raises(RouteError):
        route((-5.0, 0.0), (5.0, 0.0), wall, clearance=0.1, workspace_radius=9.2)


def _scene_case(rng: np.random.Generator, dim: int) -> tuple:
    m = int(rng.integers(1, 9))
    balls = [Ball(tuple(rng.uniform(-6, 6, dim)), float(rng.uniform(0.3, 2.0))) for _ in range(m)]
    return balls, float(rng.uniform(0.05, 0.5))


@pytest.mark.parametrize("dim, cases", [(2, 160), (3, 24)])
def test_the_kept_graph_finds_the_routes_of_the_one_shot_search(dim, cases):
    """The graph of the sets kept per world (SetGraph, its tree toward each goal) is the one-shot
    search's graph: the same routes exist, with the same length, from random starts to random goal
    balls, starts and goals inside an inflation included; and the route it returns stays clear."""
    rng = np.random.default_rng(dim)
    compared = 0
    for _ in range(cases):
        balls, clearance = _scene_case(rng, dim)
        for _ in range(3):
            s, g = rng.uniform(-8, 8, dim), rng.uniform(-8, 8, dim)
            gr = float(rng.choice([0.0, 0.5, 1.5]))
            kw = dict(clearance=clearance, workspace_radius=12.0, goal_radius=gr, samples=40)
            try:
                want = route(s, g, balls, cache=False, **kw).length
            except RouteError:
                want = None
            try:
                got = route(s, g, balls, **kw)
            except RouteError:
                got = None
            assert (got is None) == (want is None)
            if got is None:
                continue
            compared += 1
            assert got.length == pytest.approx(want, rel=1e-9)
            pts = np.asarray(got.points)
            c = np.array([b.center for b in balls])
            r = np.array([b.radius for b in balls])
            inner = segment_clearance(pts[1:-2], pts[2:-1], c, r) if len(pts) > 3 else np.zeros((0, 1))
            assert np.all(inner >= 0.5 * clearance * (1 - 1e-6))
    assert compared > cases  # most cases have a route
