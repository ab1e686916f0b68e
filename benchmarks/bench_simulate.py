"""Benchmark: the paper world's simulation (issue: worlds, controllers, simulator).

Run: python benchmarks/bench_simulate.py

Reports medians over repeated in-process runs of ``api.run`` on specs/paper.yaml (and the CDC
variant), the number of right-hand-side evaluations, and the cost per evaluation of the closed-loop
field (u_γ + Σu_β at one state) through the one-state fast paths and through the numpy reference
they transcribe (the ratio is what justifies keeping them), beside a baseline measured in the same
process: the same RK45 integration (same tolerances, same number of steps) of a constant field,
which is scipy's own per-evaluation overhead. Goal: ≤ 0.1 s for the paper world.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from mitlnav import api
from mitlnav.control.fleet import Fleet
from mitlnav.control.modes import enter_all, rules

ROOT = Path(__file__).resolve().parent.parent


def median(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    rows = []
    for name in ("paper.yaml", "paper_cdc.yaml"):
        w = api.load_world(ROOT / "specs" / name)
        p = api.plan(api.spec_of_world(w), w)
        r = api.run(p, w)
        t_run = median(lambda p=p, w=w: api.run(p, w), 15)
        # scipy's overhead for the same number of evaluations: RK45 on ẋ = −x with the same options
        evals = r.rhs_evaluations
        o = w.simulation

        def baseline(evals: int = evals, w=w, o=o) -> None:
            # a constant field has no local error, so RK45 takes exactly max_step-sized steps:
            # as many steps (≈ evaluations / 6) as the real run, with scipy's full per-step work
            steps = max(1, evals // 6)
            solve_ivp(
                lambda t, x: np.ones_like(x),
                (0.0, float(steps)),
                np.zeros(w.dimension),
                rtol=o.rtol,
                atol=o.atol,
                max_step=1.0,
            )

        t_base = median(baseline, 15)
        rows.append((name, t_run, r.rhs_evaluations, t_base))
    print(
        "| world | median wall time | RHS evaluations | baseline: RK45 on a constant field, same #steps | ratio | goal |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, t, n, tb in rows:
        print(f"| {name} | {t * 1e3:.1f} ms | {n} | {tb * 1e3:.1f} ms | {t / tb:.1f}× | ≤ 100 ms |")

    # cost of one right-hand-side evaluation at states along the paper run, mode reach:A
    w = api.load_world(ROOT / "specs" / "paper.yaml")
    p = api.plan(api.spec_of_world(w), w)
    r = api.run(p, w)
    fleet = Fleet(p.automaton, w, np.asarray([w.start], dtype=float), 28.0)
    enter_all(fleet, rules(fleet))  # the start enters reach:A with its phase (eqs. 7–9)
    field = fleet.field_of(0)
    mask = np.array([m == "reach:A" for m in r.trajectory.mode])
    xs = r.trajectory.x[mask]
    ts = r.trajectory.t[mask]
    n = len(xs)

    def evaluate() -> None:
        for t, x in zip(ts, xs, strict=True):
            field(float(t), x)

    def trivial() -> None:
        for _t, x in zip(ts, xs, strict=True):
            -x  # noqa: B018 - the cost of ẋ = −x at the same states

    def reference() -> None:
        for t, x in zip(ts, xs, strict=True):
            field(float(t), x[None, :])  # a one-row batch: every term's numpy reference arithmetic

    per = median(evaluate, 9) / n
    per_base = median(trivial, 9) / n
    per_ref = median(reference, 5) / n
    print()
    print("| field | cost per evaluation | baseline ẋ = −x | ratio |")
    print("| --- | ---: | ---: | ---: |")
    print(
        f"| u_γ + Σu_β, reach:A, {n} states of the run | {per * 1e6:.1f} µs | {per_base * 1e6:.2f} µs | {per / per_base:.0f}× |"
    )
    # what the one-state fast paths (Attract's floats, Repel's 2-D floats) save over the reference
    print(
        f"| the same through the numpy reference (one-row batches) | {per_ref * 1e6:.1f} µs "
        f"| the fast paths: {per * 1e6:.1f} µs | {per_ref / per:.1f}× |"
    )


if __name__ == "__main__":
    main()
