"""Seeded random sphere worlds in which the paper's guarantees genuinely hold (tests only).

``random_sphere_world(seed)`` returns a validated :class:`mitlnav.world.model.World` with a start, two
goal regions A (circle or hold) and B (converge), obstacles O1..On and a formula shaped like the
paper's (37). By construction:

* Assumption 2 with margin: every pair of obstacles, and every obstacle and the workspace boundary,
  are separated by at least ``2·r_bar`` (so r̄ of Prop. 5 over the obstacles is ≥ ``r_bar``);
* B is separated from every obstacle by ``2·r_bar`` too, so the mode that avoids B for the
  precedence ``¬B U A`` (obstacles + B at once) also has r̄ ≥ ``r_bar`` (Prop. 5 holds there,
  unlike the paper's own B, which overlaps O1 and O2);
* A is as far from the obstacles and from B, so A's centre is outside every δ-shell (δ ≤ 0.9·r̄)
  and A's circle task stays clear of the obstacles;
* the start lies in free space, at least ``2·r_bar`` from every obstacle, outside A and B, and at
  least 10° off every ray Mᵢ of eq. (29) for both goals (a start on a ray is a measure-zero case
  that the paper's field handles only through its ⊥ term);
* the times are feasible: each reach gets several seconds (Prop. 2 then guarantees it), and B's
  converge gain finishes from B's boundary in t_b (2√r_b/k_b = t_b).
"""

from __future__ import annotations

import math

import numpy as np

from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import World

__all__ = ["random_sphere_world", "RAY_CLEARANCE_DEG"]

RAY_CLEARANCE_DEG = 10.0


def _ray_angle_deg(x: np.ndarray, p: np.ndarray, goal: np.ndarray) -> float:
    """The angle between x − p and the ray direction p − goal (0 on Mᵢ)."""
    q, w = x - p, p - goal
    c = float(q @ w / (np.linalg.norm(q) * np.linalg.norm(w)))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def random_sphere_world(
    seed: int,
    n: int = 2,
    n_obstacles: int = 6,
    *,
    workspace_radius: float = 10.0,
    r_bar: float = 0.4,
    max_tries: int = 20_000,
) -> World:
    """A random world in ``n`` dimensions with ``n_obstacles`` obstacles (see the module docstring).

    Raises ``RuntimeError`` if rejection sampling cannot place everything (too many obstacles).
    """
    rng = np.random.default_rng(seed)
    gap = 2.0 * r_bar
    r_w = workspace_radius
    placed: list[tuple[np.ndarray, float]] = []  # A, B, then obstacles: all pairwise ≥ gap apart

    def sample(radius: float) -> np.ndarray:
        for _ in range(max_tries):
            direction = rng.normal(size=n)
            direction /= np.linalg.norm(direction)
            c = direction * (r_w - radius - gap) * rng.uniform() ** (1.0 / n)  # uniform in the ball
            if np.linalg.norm(c) + radius + gap > r_w:
                continue
            if all(np.linalg.norm(c - p) >= radius + r + gap for p, r in placed):
                return c
        raise RuntimeError(f"seed {seed}: cannot place a ball of radius {radius:g}")

    r_a = float(rng.uniform(0.6, 1.0))
    a = sample(r_a)
    placed.append((a, r_a))
    r_b = float(rng.uniform(0.8, 1.5))
    b = sample(r_b)
    placed.append((b, r_b))
    obstacles: list[tuple[np.ndarray, float]] = []
    for _ in range(n_obstacles):
        r = float(rng.uniform(0.6, 1.6))
        c = sample(r)
        placed.append((c, r))
        obstacles.append((c, r))

    for _ in range(max_tries):
        x0 = rng.uniform(-r_w, r_w, size=n)
        if np.linalg.norm(x0) > r_w - gap:
            continue
        if any(np.linalg.norm(x0 - c) < r + gap for c, r in obstacles):
            continue
        if np.linalg.norm(x0 - a) <= r_a + gap or np.linalg.norm(x0 - b) <= r_b + gap:
            continue
        if any(_ray_angle_deg(x0, c, g) < RAY_CLEARANCE_DEG for c, _ in obstacles for g in (a, b)):
            continue
        break
    else:
        raise RuntimeError(f"seed {seed}: cannot place the start")

    ta = float(rng.choice([2.0, 3.0]))
    tb = float(rng.choice([2.0, 3.0]))
    tu = ta + float(rng.uniform(5.0, 8.0))
    te = tu + float(rng.uniform(5.0, 8.0))
    avoid = " & ".join(f"G !O{i + 1}" for i in range(n_obstacles))
    formula = (
        f"let ta = {ta:g}\nlet tb = {tb:g}\nlet tu = {tu:.6g}\nlet te = {te:.6g}\n"
        "F[0, te + tb] G[0, tb] B & (!B U[0, tu] G[0, ta] A)" + (f" & {avoid}" if avoid else "") + "\n"
    )
    task_a = {"circle": {"speed": 1.0, "direction": "clockwise"}} if rng.random() < 0.7 else "hold"
    data = {
        "formula": formula,
        "workspace": {"radius": r_w},
        "start": [float(v) for v in x0],
        "regions": {
            "A": {"center": [float(v) for v in a], "radius": r_a, "task": task_a},
            "B": {
                "center": [float(v) for v in b],
                "radius": r_b,
                "task": {"converge": {"gain": 2.0 * math.sqrt(r_b) / tb}},
            },
        },
        "obstacles": [{"center": [float(v) for v in c], "radius": r} for c, r in obstacles],
        "controller": {"k": 1.0, "delta": "auto"},
        "robot": {"max_speed": None},  # the paper's unbounded robot (its guarantees assume no speed limit)
    }
    return world_from_mapping(data, path=f"<random world {seed}>")
