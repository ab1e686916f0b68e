"""Benchmark: sweeps of the paper world (issue: ``mitlnav sweep``), and the batch engine's agreement.

Run: python benchmarks/bench_sweep.py [N_TIMING] [N_AGREE]

1. Timing, side by side on the same N_TIMING starts (uniform in free space, seed 1; default 200):
   the batch engine with the numba field kernel, the batch engine on numpy alone, the ``solve_ivp``
   simulator run by run in this process, and the ``solve_ivp`` simulator on a 2-worker
   ``distributed.LocalCluster``. Integration only (no verdicts), medians of 3 repetitions, per run
   and as ratios against the serial ``solve_ivp`` baseline; CPU time of this process beside wall
   time (the machine may be shared).
2. The whole ``api.sweep`` (integration + verdicts) for 2 000 starts in this process and on the
   2-worker LocalCluster, wall and CPU time (the cluster's CPU time is in its workers).
3. Agreement on N_AGREE random starts (default 1000): the same outcome, event times τᵢ and minimum
   clearance, batch engine against ``solve_ivp``.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

from mitlnav import api
from mitlnav import sweep as sw
from mitlnav.control.batch import simulate_batch
from mitlnav.control.simulate import simulate

ROOT = Path(__file__).resolve().parent.parent


def timed(fn, repeat: int = 3) -> tuple[float, float]:
    """Median wall and CPU seconds of ``fn()``."""
    walls, cpus = [], []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus)


def _reference_chunk(plan, world, t_final, starts):
    return [simulate(plan.automaton, world, x0=s, t_final=t_final).outcome for s in starts]


def main() -> None:
    sys.stdout.reconfigure(line_buffering=True)  # each table as soon as it is measured
    n_time = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    n_agree = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    w = api.load_world(ROOT / "specs" / "paper.yaml")
    p = api.plan(api.spec_of_world(w), w)
    T = api.simulation_horizon(p)
    starts = sw.uniform_starts(w, n_time, 1)
    simulate_batch(p.automaton, w, starts[:2], t_final=T)  # compile (or load) the numba kernel

    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None, silence_logs=50)
    client = Client(cluster)
    client.run(lambda: __import__("mitlnav.control.simulate"))

    def on_cluster() -> None:
        chunks = np.array_split(starts, 8)
        futs = [client.submit(_reference_chunk, p, w, T, c, pure=False) for c in chunks]
        client.gather(futs)

    rows = [
        ("batch engine, numba kernel", timed(lambda: simulate_batch(p.automaton, w, starts, t_final=T))),
        (
            "batch engine, numpy only",
            timed(lambda: simulate_batch(p.automaton, w, starts, t_final=T, engine="numpy")),
        ),
        ("solve_ivp, serial", timed(lambda: [simulate(p.automaton, w, x0=s, t_final=T) for s in starts], 1)),
        ("solve_ivp, LocalCluster (2 workers)", timed(on_cluster, 1)),
    ]
    base = rows[2][1][0]
    print(f"integration of {n_time} starts of specs/paper.yaml (medians)\n")
    print("| engine | wall s | ms / run | CPU s (this process) | vs solve_ivp serial |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, (wall, cpu) in rows:
        print(f"| {name} | {wall:.2f} | {1e3 * wall / n_time:.1f} | {cpu:.2f} | {base / wall:.1f}× |")

    n_sweep = 2000
    big = sw.uniform_starts(w, n_sweep, 0)
    wall_s, cpu_s = timed(lambda: api.sweep(p, w, big), 1)
    wall_c, cpu_c = timed(lambda: api.sweep(p, w, big, client=client), 1)
    print(f"\napi.sweep of {n_sweep} starts (integration + verdicts)\n")
    print("| where | wall s | ms / run | CPU s (this process) |")
    print("| --- | ---: | ---: | ---: |")
    print(f"| in this process | {wall_s:.1f} | {1e3 * wall_s / n_sweep:.1f} | {cpu_s:.1f} |")
    print(f"| LocalCluster, 2 workers | {wall_c:.1f} | {1e3 * wall_c / n_sweep:.1f} | {cpu_c:.1f} |")
    client.close()
    cluster.close()

    # agreement with the reference
    agree = sw.uniform_starts(w, n_agree, 7)
    batch = simulate_batch(p.automaton, w, agree, t_final=T)
    same = 0
    d_tau, d_cl = 0.0, 0.0
    for s, b in zip(agree, batch, strict=True):
        ref = simulate(p.automaton, w, x0=s, t_final=T)
        if ref.outcome != b.outcome or ref.events.keys() != b.events.keys():
            continue
        same += 1
        d_tau = max([d_tau, *(abs(b.events[k] - v) for k, v in ref.events.items())])
        d_cl = max(d_cl, abs(b.min_clearance - ref.min_clearance))
    print(f"\nagreement on {n_agree} random starts (seed 7), batch engine vs solve_ivp\n")
    print("| same outcome and events | max Δτ (s) | max Δ clearance (m) |")
    print("| ---: | ---: | ---: |")
    print(f"| {same} / {n_agree} = {100.0 * same / n_agree:.2f} % | {d_tau:.2g} | {d_cl:.2g} |")


if __name__ == "__main__":
    main()
