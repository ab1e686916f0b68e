"""Benchmark: the cost of one executor tick, against one evaluation of the continuous-time field.

Run: python benchmarks/bench_executor.py [--rate 1000] [--repeat 5]

The paper world (``specs/paper.yaml``) flown by :class:`mitlnav.Executor` from its start at RATE Hz
(an ideal loop: each command held exactly), to the end of its last task; the median cost of a tick
(``Executor.step``: prediction, the mode rules, the held command and its safety projection, the
report) per mode kind, over REPEAT runs, beside the baseline measured in the same process: one
evaluation of the same mode's continuous-time field u_γ + Σu_β (or the task law + Σu_β) at the same
states through its fast one-state path — what any controller of this plan computes per tick. The
issue's bar: ≤ 100 µs a tick, so that a Python loop can run at 1 kHz.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from mitlnav import api
from mitlnav.control.executor import Executor, start_state

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    w = api.load_world(ROOT / "specs" / "paper.yaml")
    p = api.plan(api.spec_of_world(w), w)
    dt = 1.0 / a.rate
    ticks: dict[str, list[float]] = defaultdict(list)
    fields: dict[str, list[float]] = defaultdict(list)
    for _ in range(a.repeat):
        ex = Executor(p, w)
        s = start_state(p.automaton, w, w.start)
        t = 0.0
        while t < 13.0:
            t0 = time.perf_counter()
            c = ex.step(t, s)
            ticks[c.mode.split(":")[0]].append(time.perf_counter() - t0)
            fl = ex.fleet
            if fl is not None and c.status == "running":
                f = fl.field_of(0)
                t1 = time.perf_counter()
                f(t, s)
                fields[c.mode.split(":")[0]].append(time.perf_counter() - t1)
            s = s + np.array(c.u) * dt
            t += dt
    print(f"`specs/paper.yaml` at {a.rate:g} Hz, {a.repeat} runs\n")
    print("| mode kind | ticks | median tick | baseline: the field once | ratio |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for kind in ("reach", "task", "done"):
        if kind not in ticks:
            continue
        med = statistics.median(ticks[kind])
        base = statistics.median(fields[kind]) if fields.get(kind) else float("nan")
        ratio = med / base if base == base else float("nan")
        print(f"| {kind} | {len(ticks[kind])} | {med * 1e6:.1f} µs | {base * 1e6:.1f} µs | {ratio:.1f}× |")
    allt = [x for v in ticks.values() for x in v]
    print(
        f"\nall ticks: median {statistics.median(allt) * 1e6:.1f} µs, 99th percentile {np.percentile(allt, 99) * 1e6:.1f} µs"
    )


if __name__ == "__main__":
    main()
