"""Benchmark: every example world's sweep under disturbances — is any start trapped?

Run: python benchmarks/bench_trapfree.py [--starts 100] [--repeats 2] [--seed 3] [WORLD ...]

For each example world in ``specs/`` (or the WORLDs named) and each bound d — 0.2 (the bound of
the sweep examples in docs/sweeps.md; a tenth of ``max_speed`` for a slower robot) and, for the worlds of the disturbance-tolerance table in
docs/studies.md, the largest bound listed there for a smooth random disturbance — the world's plan
is swept from STARTS seeded random free starts, REPEATS runs each under its own seeded random
disturbance ‖w(t)‖ ≤ d (``api.sweep``, in this process). Every reach is routed from where the robot
is when it is entered and re-checks its way every 0.5 s under the disturbance (docs/guidance.md §4),
so no run should stall in a trap. The table gives the runs, the satisfied ones and their least
robustness, the failures by cause, and how many stalled (the trap count). A world whose plan the
bound refuses (a task the disturbance would push out of its margin) is listed as refused, with why.
"""

from __future__ import annotations

import argparse
import math
import time
from collections import Counter
from pathlib import Path

from mitlnav import api
from mitlnav import sweep as sw
from mitlnav.errors import MitlError

SPECS = Path(__file__).resolve().parent.parent / "specs"

#: docs/studies.md, "Disturbance tolerance": the largest smooth random bound each world accepts.
LARGEST = {
    "paper": 0.984,
    "paper_robot": 0.937,
    "paper_unicycle": 0.906,
    "chain": 0.937,
    "fig2": 0.984,
    "space": 0.984,
    "stay": 0.937,
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("worlds", nargs="*")
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--seed", type=int, default=3)
    a = ap.parse_args()
    names = a.worlds or sorted(p.stem for p in SPECS.glob("*.yaml"))
    print("| world | d | runs | satisfied | least robustness (satisfied) | failures by cause | stalled | s |")
    print("| --- | ---: | ---: | ---: | ---: | --- | ---: | ---: |")
    stalled_total = 0
    trapped: list[str] = []
    for name in names:
        base = api.load_world(SPECS / f"{name}.yaml")
        speed = base.robot.max_speed if base.robot.max_speed is not None else math.inf
        first = min(0.2, 0.1 * speed)  # a slow robot (lab_robot's 0.22 m/s): a tenth of its speed
        for d in sorted({first, LARGEST.get(name, first)}):
            w = sw.with_disturbance(base, d, "random")
            t0 = time.perf_counter()
            try:
                p = api.plan(api.spec_of_world(w), w)
            except MitlError as e:
                print(f"| {name} | {d:g} | refused: {str(e).splitlines()[0][:110]} | | | | | |")
                continue
            starts = sw.uniform_starts(w, a.starts, a.seed)
            table = api.sweep(p, w, starts, repeats=a.repeats, seed=a.seed)
            rows = table.rows
            ok = [r for r in rows if r.satisfied is True]
            least = min((r.robustness for r in ok), default=math.nan)
            causes = Counter(r.cause for r in rows if r.satisfied is not True)
            stalled = causes.get("stalled", 0)
            stalled_total += stalled
            trapped += [
                f"{name}, d = {d:g}, start {tuple(round(c, 4) for c in r.start)}: {r.reason}"
                for r in rows
                if r.cause == "stalled"
            ]
            text = ", ".join(f"{c} {k}" for c, k in sorted(causes.items())) or "none"
            print(
                f"| {name} | {d:g} | {len(rows)} | {len(ok)} | {least:.4g} | {text} | {stalled} | "
                f"{time.perf_counter() - t0:.1f} |"
            )
    print(f"\nstalled runs in all: {stalled_total}")
    for line in trapped:
        print(f"  {line}")


if __name__ == "__main__":
    main()
