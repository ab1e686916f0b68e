"""Seeded random *crowded* sphere worlds, where the paper's field alone gets trapped (tests and benchmarks).

``crowded_world(seed, n)`` returns a validated :class:`mitlnav.world.model.World` in ``n`` dimensions
with a formula shaped like the paper's (37), ``F[0, te+tb] G[0, tb] B ∧ (¬B U[0, tu] G[0, ta] A)
∧ ⋀ □¬Oᵢ``, in which the assumptions of Prop. 5 deliberately fail:

* a cluster of 3–6 obstacles near the straight line from the start to A, each placed against an
  earlier one at a centre distance rᵢ + rⱼ + g with g ∈ [0.005, 0.1] (obstacles must be disjoint,
  Assumption 2, but these are closer than any comfortable 2δ);
* the region B, avoided while A is reached (¬B U …), overlaps an obstacle on the approach — a
  cluster member in half of the worlds, a lone obstacle in the others — on its side facing the
  start, give or take, as the paper's B overlaps O1 and O2 (B's centre stays 0.2–0.5 outside that
  obstacle so its converge task can run);
* 2–4 more obstacles, separated from everything else by at least 0.8.

The start and A are in free space with clearance; the time budgets are generous (t_u = 14 s to
begin A's task, t_e = 30 s for B), so a mission is feasible exactly when a route exists.
"""

from __future__ import annotations

import numpy as np

from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import World

__all__ = ["crowded_world"]


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


def crowded_world(seed: int, n: int = 2, *, workspace_radius: float = 12.0, max_tries: int = 5000) -> World:
    """A crowded random world (see the module docstring); ``RuntimeError`` if sampling fails."""
    rng = np.random.default_rng(seed)
    r_w = workspace_radius

    def inside(c: np.ndarray, r: float, pad: float = 0.3) -> bool:
        return float(np.linalg.norm(c)) + r + pad <= r_w

    r_a = float(rng.uniform(0.7, 1.0))
    for _ in range(max_tries):
        a = _unit(rng, n) * rng.uniform(0.0, 6.0)
        x0 = _unit(rng, n) * rng.uniform(0.0, r_w - 1.0)
        if np.linalg.norm(x0 - a) >= 8.0:
            break
    else:
        raise RuntimeError(f"seed {seed}: cannot place A and the start")
    obstacles: list[tuple[np.ndarray, float]] = []

    def clear_of_ends(c: np.ndarray, r: float) -> bool:
        return np.linalg.norm(c - a) >= r + r_a + 0.6 and np.linalg.norm(c - x0) >= r + 0.6

    # the cluster, around the middle of the straight approach
    k = int(rng.integers(3, 7))
    mid = 0.5 * (a + x0)
    cluster: list[tuple[np.ndarray, float]] = []
    for _ in range(max_tries):
        r = float(rng.uniform(0.8, 1.6))
        if not cluster:
            c = mid + _unit(rng, n) * rng.uniform(0.0, 1.0)
        else:
            pc, pr = cluster[int(rng.integers(len(cluster)))]
            g = float(rng.uniform(0.005, 0.1))
            c = pc + _unit(rng, n) * (pr + r + g)
        if not (inside(c, r) and clear_of_ends(c, r)):
            continue
        if any(np.linalg.norm(c - q) < r + s + 0.005 for q, s in cluster):  # disjoint (Assumption 2)
            continue
        cluster.append((c, r))
        if len(cluster) == k:
            break
    else:
        raise RuntimeError(f"seed {seed}: cannot place the cluster")
    obstacles += cluster

    def separated(c: np.ndarray, r: float, gap: float) -> bool:
        return all(np.linalg.norm(c - q) >= r + s + gap for q, s in obstacles)

    # the obstacle B overlaps (a cluster member, or a new lone one), then B itself
    r_b = float(rng.uniform(1.0, 1.6))
    on_cluster = bool(rng.random() < 0.5)
    for _ in range(max_tries):
        if on_cluster:
            c, r = cluster[int(rng.integers(len(cluster)))]
        else:  # a lone obstacle on the straight approach, a quarter to three quarters of the way
            r = float(rng.uniform(0.8, 1.6))
            c = x0 + rng.uniform(0.25, 0.75) * (a - x0) + _unit(rng, n) * rng.uniform(0.0, 1.5)
            if not (inside(c, r) and clear_of_ends(c, r) and separated(c, r, 0.8)):
                continue
        # B on the obstacle's side facing the start, give or take: a pocket opening toward the robot
        toward = (x0 - c) / np.linalg.norm(x0 - c) + 0.8 * _unit(rng, n)
        b = c + toward / np.linalg.norm(toward) * (r + rng.uniform(0.2, 0.5))
        if not inside(b, r_b, 0.1):
            continue
        if np.linalg.norm(b - a) < r_a + r_b + 0.5 or np.linalg.norm(b - x0) < r_b + 0.3:
            continue
        others_ok = all(np.linalg.norm(b - q) >= s + 0.2 for q, s in obstacles)
        if others_ok:
            if not on_cluster:
                obstacles.append((c, r))
            break
    else:
        raise RuntimeError(f"seed {seed}: cannot place B")
    for _ in range(int(rng.integers(2, 5))):
        for _ in range(max_tries):
            r = float(rng.uniform(0.6, 1.4))
            c = _unit(rng, n) * rng.uniform(0.0, r_w - r - 0.5)
            if not (inside(c, r) and clear_of_ends(c, r) and separated(c, r, 0.8)):
                continue
            if np.linalg.norm(c - b) < r + r_b + 0.8:
                continue
            obstacles.append((c, r))
            break
    names = [f"O{i + 1}" for i in range(len(obstacles))]
    formula = (
        "let ta = 2\nlet tb = 2\nlet tu = 14\nlet te = 30\n"
        "F[0, te + tb] G[0, tb] B & (!B U[0, tu] G[0, ta] A) & " + " & ".join(f"G !{o}" for o in names) + "\n"
    )
    data = {
        "formula": formula,
        "workspace": {"radius": r_w},
        "start": [float(v) for v in x0],
        "regions": {
            "A": {"center": [float(v) for v in a], "radius": r_a, "task": "hold"},
            "B": {
                "center": [float(v) for v in b],
                "radius": r_b,
                "task": {"converge": {"gain": float(np.sqrt(r_b))}},
            },
        },
        "obstacles": [{"center": [float(v) for v in c], "radius": r} for c, r in obstacles],
        "controller": {"k": 1.0, "delta": "auto", "margin": 1e-3},
    }
    return world_from_mapping(data, path=f"<crowded world {seed}, n = {n}>")
