"""The executor driven at a high rate against the continuous-time reference, on random starts.

Run: python benchmarks/bench_executor_agreement.py [--starts 100] [--rate 1000] [--seed 11] [WORLD ...]

For each world (default ``paper``: ``specs/paper.yaml``, Section V) and each of STARTS seeded
random free starts: the plan is flown twice from that start --

* by :class:`mitlnav.Executor` in a loop of our own at RATE Hz, without noise or latency: each
  command held exactly over its period (the single integrator's straight segment, the unicycle's
  arc), to the plan's horizon (once ``done`` or ``violated`` the command is zero), the log labelled
  by ``Executor.trajectory``;
* by ``simulate``'s continuous-time reference (``api.run(plan, world, engine="reference")``,
  ``solve_ivp`` with located events).

Per start it compares the outcome (the executor's ``done`` against the reference's outcome
``done``; anything else on both sides counts as the same failure), the events τᵢ (the same names,
the largest difference; every start beyond 1e-3 s is listed) and the verdict of the original formula on
both trajectories. The bar: the same outcome on every start, τᵢ within 1e-3 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from mitlnav import api
from mitlnav import sweep as sw
from mitlnav.control.executor import Executor, start_state
from mitlnav.control.plant import Base
from mitlnav.trajectory import Trajectory  # noqa: TC001

SPECS = Path(__file__).resolve().parent.parent / "specs"


def fly(p, w, x0, rate: float) -> tuple[Executor, Trajectory]:
    """The executor in a plain loop at ``rate`` Hz to the plan's horizon: every command held exactly
    for 1/rate s (after ``done`` or ``violated`` the command is zero: the robot stands)."""
    ex = Executor(p, w)
    s = start_state(p.automaton, w, x0)
    base = Base.of(w.robot)
    vel = np.zeros(2 if w.robot.is_unicycle else w.dimension)
    T = api.simulation_horizon(p)
    dt = 1.0 / rate
    ts, xs = [0.0], [s.copy()]
    k = 0
    while k * dt < T:
        c = ex.step(k * dt, s)
        samples: list[tuple[float, np.ndarray]] = []
        s, vel = base.advance(s, vel, np.array(c.u), k * dt, dt, None, samples)
        for tt, ss in samples:
            ts.append(tt)
            xs.append(ss.copy())
        k += 1
    return ex, ex.trajectory(ts, xs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("worlds", nargs="*", default=["paper"])
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args()
    print(
        "| world | starts | same outcome | same events | max Δτ (s) | same verdict | done | "
        "s executor / reference |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name in a.worlds:
        w = api.load_world(SPECS / f"{name}.yaml")
        p = api.plan(api.spec_of_world(w), w)
        starts = sw.uniform_starts(w, a.starts, a.seed)
        same = same_ev = same_v = done = 0
        dtau = 0.0
        c_ex = c_ref = 0.0
        odd: list[str] = []
        late: list[str] = []
        for i, x0 in enumerate(starts):
            c0 = time.process_time()
            ex, traj = fly(p, w, tuple(x0), a.rate)
            c1 = time.process_time()
            ref = api.run(p, _at(w, x0), engine="reference")
            c2 = time.process_time()
            c_ex += c1 - c0
            c_ref += c2 - c1
            ok_ex = ex.status == "done"
            ok_ref = ref.outcome == "done"
            done += ok_ref
            same += ok_ex == ok_ref
            ref_ev = {k: v for k, v in ref.events.items() if k}
            if ref_ev.keys() == ex.events.keys():
                same_ev += 1
                if ref_ev:
                    d_i = max(abs(ex.events[k] - v) for k, v in ref_ev.items())
                    dtau = max(dtau, d_i)
                    if d_i > 1e-3:
                        late.append(f"start {i} {tuple(round(float(c), 4) for c in x0)}: Δτ = {d_i:.2g} s")
            v_ex = api.check(p.spec, traj, w).satisfied
            v_ref = api.check(p.spec, ref.trajectory, w).satisfied
            same_v += v_ex == v_ref
            if ok_ex != ok_ref or ref_ev.keys() != ex.events.keys() or v_ex != v_ref:
                odd.append(
                    f"start {i} {tuple(round(float(c), 4) for c in x0)}: executor {ex.status} "
                    f"{sorted(ex.events)}, reference {ref.outcome} ({ref.reason}) {sorted(ref_ev)}, "
                    f"verdicts {v_ex} / {v_ref}"
                )
        n = len(starts)
        print(
            f"| {name} | {n} | {same} | {same_ev} | {dtau:.2g} | {same_v} | {done} | "
            f"{c_ex:.1f} / {c_ref:.1f} |"
        )
        for line in odd + late:
            print(f"  {line}")


def _at(w, x0):
    return dataclasses.replace(w, start=tuple(float(c) for c in x0))


if __name__ == "__main__":
    main()
