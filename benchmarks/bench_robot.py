"""Benchmark: real robots — a seeded study of random worlds, and the disturbance each example world tolerates.

Run: python benchmarks/bench_robot.py [--worlds N] [--quick] [--stress slow|fast]

1. Study. ``N`` (default 240) random sphere worlds shaped like Section V (``tests/worlds.py``), a
   third each 2-D single integrator, 3-D single integrator and 2-D unicycle, with a random body
   radius (0–0.3), speed limit (1.5–8) and margin (0.005–0.1); the unicycle also draws ℓ (0.05–0.15)
   and a turn-rate limit (10–30 rad/s). Every world is either refused before the run (the reason is
   counted) or run and checked: accepted means done, satisfied, robustness ≥ margin and the
   trajectory's finite-difference speed ≤ max_speed. A failure after a preflight *without*
   warnings is the figure to drive to 0; failures after a preflight warning about max_speed or
   about thin δ-shells (docs/numerics.md §5) are counted apart (both are failures). The preflight refuses legs that u_γ's speed-limited funnel
   cannot fly (docs/design.md §4).
   ``--stress``: worlds beyond those ranges instead (:func:`stress_world`): ``slow`` robots
   (max_speed 1.2–3, tight deadlines) or ``fast`` ones (3–12, turn rates from 5 rad/s, ℓ to 0.2).
2. Disturbance tolerance. For each example world, the largest bound d of a seeded smooth random
   disturbance (and of a constant drift) with which the run is still accepted, by bisection on
   [0, 4] (8 steps; the table gives the bracket's lower end rounded down to 3 decimals, the bound
   that tests/test_robot.py flies every example world at).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from worlds import random_sphere_world  # noqa: E402

from mitlnav import api  # noqa: E402
from mitlnav.errors import MitlError  # noqa: E402
from mitlnav.world.loader import world_from_mapping  # noqa: E402
from mitlnav.world.model import Robot, World  # noqa: E402


def robot_world(seed: int, kind: str) -> World:
    """A random world with a random robot: ``kind`` is ``si2``, ``si3`` or ``uni``."""
    n = 3 if kind == "si3" else 2
    w = random_sphere_world(seed, n)
    rng = np.random.default_rng(10_000 + seed)
    radius = float(rng.uniform(0.0, 0.3))
    speed = float(rng.uniform(1.5, 8.0))
    margin = float(rng.uniform(0.005, 0.1))
    if kind == "uni":
        robot = Robot(radius, speed, "unicycle", float(rng.uniform(0.05, 0.15)), float(rng.uniform(10, 30)))
    else:
        robot = Robot(radius, speed)
    return dataclasses.replace(w, robot=robot, margin=margin)


def stress_world(i: int, slow: bool) -> World:
    """World ``i`` of the stress study: seeds from 1000, body radius 0–0.4, margin 0.005–0.15, the
    unicycle's ℓ 0.05–0.2 and turn rate 5–30 rad/s, and ``max_speed`` 1.2–3 (``slow``: deadlines
    tight for the robot) or 3–12 (fast robots with slow turns)."""
    kind = ("si2", "si3", "uni")[i % 3]
    w = random_sphere_world(1000 + i // 3, 3 if kind == "si3" else 2)
    rng = np.random.default_rng(77_000 + i)
    lo, hi = (1.2, 3.0) if slow else (3.0, 12.0)
    radius, speed, margin = rng.uniform(0.0, 0.4), rng.uniform(lo, hi), rng.uniform(0.005, 0.15)
    if kind == "uni":
        robot = Robot(
            float(radius), float(speed), "unicycle", float(rng.uniform(0.05, 0.2)), float(rng.uniform(5, 30))
        )
    else:
        robot = Robot(float(radius), float(speed))
    return dataclasses.replace(w, robot=robot, margin=float(margin))


def classify(w: World) -> tuple[str, str]:
    """(outcome, detail): refused / accepted / failed-clean / failed-warned."""
    spec = api.spec_of_world(w)
    try:
        p = api.plan(spec, w)
    except MitlError as e:
        return "refused", str(e).split(":")[-1].strip()[:60] if ":" in str(e) else str(e)[:60]
    r = api.run(p, w)
    v = api.check(spec, r.trajectory, w)
    traj = r.trajectory
    fd = np.linalg.norm(np.diff(traj.x, axis=0), axis=1) / np.diff(traj.t)
    limit = w.robot.max_speed
    speed_ok = limit is None or bool(np.all(fd <= limit))
    if api.accepted(r, v) and speed_ok:
        return "accepted", ""
    warned = any("max_speed" in x or "thin δ-shells" in x for x in p.warnings)
    why = r.reason if r.outcome != "done" else f"robustness {v.robustness:.3g} < margin {w.margin:.3g}"
    if not speed_ok:
        why = f"speed {float(fd.max()):.4g} > {limit:g}"
    return ("failed-warned" if warned else "failed-clean"), why[:100]


def study(n_worlds: int, stress: str | None = None) -> None:
    rows: dict[str, Counter[str]] = {}
    failures: list[tuple[str, int, str, str]] = []
    reasons: Counter[str] = Counter()
    kinds = ("si2", "si3", "uni")
    for i in range(n_worlds):
        kind = kinds[i % 3]
        seed = i // 3
        try:
            w = robot_world(seed, kind) if stress is None else stress_world(i, stress == "slow")
        except RuntimeError:
            continue
        outcome, detail = classify(w)
        rows.setdefault(kind, Counter())[outcome] += 1
        if outcome == "refused":
            reasons[detail] += 1
        elif outcome.startswith("failed"):
            failures.append((kind, seed if stress is None else i, outcome, detail))
    names = {"si2": "2-D single integrator", "si3": "3-D single integrator", "uni": "2-D unicycle"}
    cols = ("accepted", "refused", "failed-warned", "failed-clean")
    print("| robot | worlds | " + " | ".join(cols) + " |")
    print("| --- | ---: | " + " | ".join("---:" for _ in cols) + " |")
    for kind in kinds:
        c = rows.get(kind, Counter())
        print(f"| {names[kind]} | {sum(c.values())} | " + " | ".join(str(c[k]) for k in cols) + " |")
    print()
    for reason, count in reasons.most_common(6):
        print(f"refused {count}×: {reason}")
    for kind, seed, outcome, detail in failures:
        label = "seed" if stress is None else "stress world"
        print(f"{outcome}: {names[kind]} {label} {seed}: {detail}")


def tolerance(path: Path, kind: str) -> float:
    data = yaml.safe_load(path.read_text())

    def ok(d: float) -> bool:
        data.setdefault("simulation", {})["disturbance"] = {"bound": d, "kind": kind, "seed": 0}
        try:
            w = world_from_mapping(data, path=path, base_dir=path.parent)
            spec = api.spec_of_world(w)
            p = api.plan(spec, w)
            r = api.run(p, w)
            return api.accepted(r, api.check(spec, r.trajectory, w))
        except MitlError:
            return False

    lo, hi = 0.0, 4.0
    if ok(hi):
        return hi
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def disturbances(quick: bool) -> None:
    worlds = ["paper.yaml", "paper_robot.yaml", "paper_unicycle.yaml"]
    if not quick:
        worlds += ["chain.yaml", "fig2.yaml", "space.yaml", "stay.yaml"]
    print("| world | largest d, smooth random | largest d, constant drift |")
    print("| --- | ---: | ---: |")
    for name in worlds:
        path = ROOT / "specs" / name
        # the bracket's lower end, rounded down to 3 decimals: the bound tests/test_robot.py flies
        lo = [math.floor(tolerance(path, kind) * 1000.0) / 1000.0 for kind in ("random", "constant")]
        print(f"| {name} | {lo[0]:g} | {lo[1]:g} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", type=int, default=240)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--stress", choices=("slow", "fast"), help="the stress study's worlds instead")
    args = ap.parse_args()
    study(args.worlds, args.stress)
    print()
    disturbances(args.quick)


if __name__ == "__main__":
    main()
