"""Benchmark: plans flown in a sampled control loop — a seeded study of random worlds and robots.

Run: python benchmarks/bench_sampled.py [--worlds N] [--jobs J] [--first K]

``N`` (default 240) random sphere worlds shaped like Section V (``tests/worlds.py``), a third each
2-D single integrator, 3-D single integrator and 2-D unicycle, with the robot of
``benchmarks/bench_robot.py`` (body radius 0–0.3 m, speed limit 1.5–8 m/s, margin 0.005–0.1 m; the
unicycle's ℓ 0.05–0.15 m and turn-rate limit 10–30 rad/s), flown in a control loop drawn per world
(:func:`loop_of`): a rate of 10, 20 or 50 Hz, a latency of 0, 1 or 2 ticks, a pose error of at most a
third of the margin, and for a third of the worlds a lagging base (a response time of 0.02–0.2 s,
half of those also with an acceleration limit of 5–30 m/s²).

Every world is either refused before the run (the reason is counted: the rate a leg needs, a leg
too fast, …) or flown (``api.run``: the executor in the sampled loop, with its seeded pose errors)
and checked: accepted means done, satisfied, and robustness ≥ the margin. A failure after a
preflight without warnings is the figure to drive to 0; failures after a warning are counted apart.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_robot import robot_world  # noqa: E402

from mitlnav import api  # noqa: E402
from mitlnav.errors import MitlError  # noqa: E402
from mitlnav.world.model import World  # noqa: E402

KINDS = ("si2", "si3", "uni")
NAMES = {"si2": "2-D single integrator", "si3": "3-D single integrator", "uni": "2-D unicycle"}


def loop_of(i: int, w: World) -> World:
    """World ``i``'s control loop (see the module docstring), seeded by i."""
    rng = np.random.default_rng(31_000 + i)
    rate = float(rng.choice([10.0, 20.0, 50.0]))
    latency = float(rng.integers(0, 3)) / rate
    noise = float(rng.uniform(0.0, w.margin / 3.0))
    response, accel = 0.0, None
    if (i // 3) % 3 == 1:  # a lagging base for a third of the worlds of each kind
        response = float(rng.uniform(0.02, 0.2))
        if rng.random() < 0.5:
            accel = float(rng.uniform(5.0, 30.0))
    robot = dataclasses.replace(
        w.robot,
        control_rate=rate,
        latency=latency,
        localization_noise=noise,
        response_time=response,
        max_accel=accel,
    )
    return dataclasses.replace(w, robot=robot)


def sampled_world(i: int) -> World:
    """World ``i`` of the study: kind ``KINDS[i % 3]``, the robot of bench_robot's seed ``i // 3``."""
    return loop_of(i, robot_world(i // 3, KINDS[i % 3]))


def classify(i: int) -> tuple[int, str, str, str, str]:
    """(i, kind, outcome, detail, loop) with outcome refused / accepted / failed-clean / failed-warned."""
    kind = KINDS[i % 3]
    try:
        w = sampled_world(i)
    except (RuntimeError, MitlError):
        return i, kind, "skipped", "no world for this seed", ""
    r = w.robot
    loop = f"{r.control_rate:g} Hz, {r.latency * (r.control_rate or 0):.0f} ticks, noise {r.localization_noise:.3g}"
    if r.response_time:
        loop += f", lag {r.response_time:.3g} s" + (f", a ≤ {r.max_accel:.3g}" if r.max_accel else "")
    spec = api.spec_of_world(w)
    try:
        p = api.plan(spec, w)
    except MitlError as e:
        text = str(e)
        key = (
            "control_rate" if "robot.control_rate" in text else text.split(": ")[1] if ": " in text else text
        )
        return i, kind, "refused", key[:80], loop
    try:
        run = api.run(p, w, noise_seed=i)
    except MitlError as e:
        return i, kind, "failed-clean", f"run error: {e}"[:140], loop
    v = api.check(spec, run.trajectory, w)
    if api.accepted(run, v):
        return i, kind, "accepted", f"{v.robustness:.4g}", loop
    warned = any("max_speed" in x or "thin δ-shells" in x for x in p.warnings)
    why = run.reason if run.outcome != "done" else f"robustness {v.robustness:.3g} < margin {w.margin:.3g}"
    return i, kind, ("failed-warned" if warned else "failed-clean"), why[:140], loop


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", type=int, default=240)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    t0 = time.perf_counter()
    ids = range(a.first, a.first + a.worlds)
    with ProcessPoolExecutor(a.jobs) as pool:
        results = list(pool.map(classify, ids, chunksize=4))
    rows: dict[str, Counter[str]] = {k: Counter() for k in KINDS}
    refused: Counter[str] = Counter()
    failures = []
    for i, kind, outcome, detail, loop in results:
        rows[kind][outcome] += 1
        if outcome == "refused":
            refused[detail] += 1
        elif outcome.startswith("failed"):
            failures.append((i, kind, outcome, detail, loop))
    cols = ("accepted", "refused", "failed-warned", "failed-clean")
    print(f"{a.worlds} worlds from {a.first}, {time.perf_counter() - t0:.0f} s\n")
    print("| robot | worlds | " + " | ".join(cols) + " |")
    print("| --- | ---: | " + " | ".join("---:" for _ in cols) + " |")
    for kind in KINDS:
        c = rows[kind]
        print(f"| {NAMES[kind]} | {sum(c[k] for k in cols)} | " + " | ".join(str(c[k]) for k in cols) + " |")
    print()
    for reason, count in refused.most_common(8):
        print(f"refused {count}×: {reason}")
    for i, kind, outcome, detail, loop in failures:
        print(f"{outcome}: world {i} ({NAMES[kind]}; {loop}): {detail}")


if __name__ == "__main__":
    main()
