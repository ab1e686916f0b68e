"""The batch engine against the solve_ivp reference on the robot models and under disturbances.

For each world (``paper_robot.yaml``: speed limit; ``paper_unicycle.yaml``: the unicycle; both and
``paper.yaml`` under seeded disturbances) N random starts, each with its own disturbance seed,
are run by the batch engine (together) and by ``simulate`` (one by one, the seed in the world):
the table gives how many outcomes agree, the largest differences of the event times τᵢ and of the
minimum clearance over the runs that do not stall (and over all runs), and the CPU seconds of each.
Then a robustness table: ``api.sweep`` of paper_robot's plan from 100 starts under random
disturbances of growing bound, R repeats per start.

    python benchmarks/bench_engine_models.py [N] [R]
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

from mitlnav import api
from mitlnav import sweep as sw
from mitlnav.control.batch import simulate_batch
from mitlnav.control.simulate import simulate

SPECS = Path(__file__).resolve().parent.parent / "specs"

CASES = [
    ("paper_robot", None, 0.0),
    ("paper_unicycle", None, 0.0),
    ("paper_robot", "random", 0.2),
    ("paper_unicycle", "random", 0.1),
    ("paper", "constant", 0.3),
]


def _seeded(w, seed):
    d = dataclasses.replace(w.simulation.disturbance, seed=seed)
    return dataclasses.replace(w, simulation=dataclasses.replace(w.simulation, disturbance=d))


def agreement(n: int) -> None:
    print(
        "| world | disturbance | same outcome | max Δτ (s), runs not stalled | max Δ clearance (m), not stalled | max Δ clearance, all | CPU s batch / reference |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for name, kind, bound in CASES:
        w = api.load_world(SPECS / f"{name}.yaml")
        if kind is not None:
            w = sw.with_disturbance(w, bound, kind)
        p = api.plan(api.spec_of_world(w), w)
        T = api.simulation_horizon(p)
        starts = sw.uniform_starts(w, n, 7)
        seeds = [sw.disturbance_seed(7, i, 0) for i in range(n)]
        simulate_batch(p.automaton, w, starts[:1], t_final=T)  # the kernel's compilation, not timed
        c0 = time.process_time()
        runs = simulate_batch(p.automaton, w, starts, t_final=T, disturbance_seeds=seeds)
        c_batch = time.process_time() - c0
        same = 0
        dtau = dcl = dcl_all = 0.0
        c0 = time.process_time()
        refs = [
            simulate(p.automaton, _seeded(w, s) if kind is not None else w, x0=x, t_final=T)
            for x, s in zip(starts, seeds, strict=True)
        ]
        c_ref = time.process_time() - c0
        for b, r in zip(runs, refs, strict=True):
            ev = {k: v for k, v in r.events.items() if k}
            if b.outcome == r.outcome and b.events.keys() == ev.keys():
                same += 1
            d_cl = abs(b.min_clearance - r.min_clearance) if math.isfinite(r.min_clearance) else 0.0
            dcl_all = max(dcl_all, d_cl)
            if r.outcome != "stalled" and b.outcome == r.outcome:
                dcl = max(dcl, d_cl)
                for k, v in ev.items():
                    if k in b.events:
                        dtau = max(dtau, abs(b.events[k] - v))
        dist = "none" if kind is None else f"{kind} {bound:g}"
        print(
            f"| {name} | {dist} | {same} / {n} | {dtau:.2g} | {dcl:.2g} | {dcl_all:.2g} | {c_batch:.2f} / {c_ref:.2f} |",
            flush=True,
        )


def robustness(n: int, repeats: int) -> None:
    w0 = api.load_world(SPECS / "paper_robot.yaml")
    starts = sw.uniform_starts(w0, n, 3)
    print()
    print(
        f"| paper_robot.yaml, {n} starts × {repeats} repeats, random disturbance ‖w‖ ≤ d | satisfied starts | satisfied runs | least robustness of a satisfied run | failures by cause |"
    )
    print("| --- | ---: | ---: | ---: | --- |")
    for d in (0.0, 0.1, 0.2, 0.3, 0.5):
        w = sw.with_disturbance(w0, d)
        p = api.plan(api.spec_of_world(w), w)
        table = api.sweep(p, w, starts, repeats=repeats if d > 0 else 1, seed=0)
        s = table.summary()
        sat = [r.robustness for r in table.rows if r.satisfied is True]
        least = f"{min(sat):.4f}" if sat else "–"
        fails = ", ".join(f"{k} {v}" for k, v in s.failures.items()) or "–"
        print(
            f"| d = {d:g} | {s.starts_satisfied} / {s.starts} | {s.satisfied} / {s.runs} | {least} | {fails} |",
            flush=True,
        )


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    r = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    agreement(n)
    robustness(100, r)
