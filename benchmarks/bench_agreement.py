"""Benchmark: the batch engine against the ``solve_ivp`` reference on many random starts.

Run: python benchmarks/bench_agreement.py [N] [SEED] [WORKERS] [WORLD]   (defaults 1000, 7, 2, paper)

N starts uniform in the free space of ``specs/WORLD.yaml`` for SEED are run by the batch engine as a
sweep runs them (:func:`mitlnav.control.batch.simulate_batch`, all at once, one automaton) and one by
one as ``mitlnav simulate`` from that start would (the world planned from the start, flown by the
reference :func:`mitlnav.control.simulate.simulate`), on a ``distributed.LocalCluster`` of WORKERS
processes, or in this process for WORKERS = 1. Every reach is routed from where the robot is when it
is entered (docs/guidance.md §4), so the two must fly the same runs. The reference's wall-clock safety net is raised to
10 minutes so that the machine's load cannot end a run: both engines then stop only on work.

Per start it compares the outcome, the set of events τᵢ and their times, the minimum clearance and
its obstacle, the right-hand-side evaluations and the mode timeline; each run is also checked on the
formula (``check.assess``) for both trajectories. It prints a summary table (for docs/studies.md) and
every disagreement with its start. The issue's bar: the same outcome on ≥ 99.9 % of the starts,
event times within 1e-3 s, clearances within 1e-4 m. ``tests/test_batch.py`` runs a 16-start version.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from mitlnav import api
from mitlnav import sweep as sw
from mitlnav.check.assess import Assessor
from mitlnav.control.batch import BatchRun, simulate_batch
from mitlnav.control.simulate import Run, simulate
from mitlnav.errors import MitlError

ROOT = Path(__file__).resolve().parent.parent


def reference_world(world: Any) -> Any:
    """The world with the reference's wall-clock safety net out of the way (work limits only)."""
    return dataclasses.replace(world, simulation=dataclasses.replace(world.simulation, max_wall_time=600.0))


def _reference_chunk(plan: Any, world: Any, t_final: float, starts: np.ndarray) -> list[Run]:
    """``mitlnav simulate`` from each start: the world planned from that start (its preflight, its
    example legs), flown by the reference; a start the plan refuses has no run (None)."""
    out = []
    for s in starts:
        w = dataclasses.replace(world, start=tuple(float(v) for v in s))
        try:
            p = api.plan(api.spec_of_world(w), w)
        except MitlError:
            p = plan
        out.append(simulate(p.automaton, w, x0=s, t_final=t_final))
    return out


@dataclasses.dataclass
class Comparison:
    """One start's differences, batch engine against the reference."""

    start: tuple[float, ...]
    same_outcome: bool
    same_events: bool
    d_tau: float
    d_clearance: float
    same_nearest: bool
    same_evaluations: bool
    same_timeline: bool
    same_verdict: bool
    detail: str


def compare(b: BatchRun, ref: Run, verdict_b: Any, verdict_r: Any) -> Comparison:
    """The differences of one start (the reference's eventless leave resets, named "", are not τs)."""
    ref_events = {k: v for k, v in ref.events.items() if k}
    same_events = b.events.keys() == ref_events.keys()
    d_tau = max((abs(b.events[k] - v) for k, v in ref_events.items() if k in b.events), default=0.0)
    d_cl = abs(b.min_clearance - ref.min_clearance)
    timeline = [m.name for m in b.modes] == [m.name for m in ref.modes]
    detail = ""
    if b.outcome != ref.outcome or not same_events:
        detail = f"batch {b.outcome} ({b.reason}) / reference {ref.outcome} ({ref.reason})"
    return Comparison(
        b.start,
        b.outcome == ref.outcome,
        same_events,
        d_tau,
        d_cl,
        b.nearest_obstacle == ref.nearest_obstacle,
        b.rhs_evaluations == ref.rhs_evaluations,
        timeline,
        (verdict_b.satisfied, verdict_b.worst) == (verdict_r.satisfied, verdict_r.worst),
        detail,
    )


def main() -> None:
    sys.stdout.reconfigure(line_buffering=True)  # type: ignore[attr-defined]
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 7
    workers = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    name = sys.argv[4] if len(sys.argv) > 4 else "paper"
    w = api.load_world(ROOT / "specs" / f"{name}.yaml")
    p = api.plan(api.spec_of_world(w), w)
    T = api.simulation_horizon(p)
    starts = sw.uniform_starts(w, n, seed)

    began = time.perf_counter()
    batch = simulate_batch(p.automaton, w, starts, t_final=T)
    t_batch = time.perf_counter() - began

    wr = reference_world(w)
    began = time.perf_counter()
    if workers > 1:
        from distributed import Client, LocalCluster

        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, dashboard_address=None, silence_logs=50
            ) as cluster,
            Client(cluster) as client,
        ):
            parts = np.array_split(starts, 8 * workers)
            futs = [client.submit(_reference_chunk, p, wr, T, c, pure=False) for c in parts]
            refs = [r for part in client.gather(futs) for r in part]
    else:
        refs = _reference_chunk(p, wr, T, starts)
    t_ref = time.perf_counter() - began

    assess = Assessor(p.spec.formula, w)
    rows = [
        compare(b, r, assess(b.trajectory), assess(r.trajectory)) for b, r in zip(batch, refs, strict=True)
    ]
    same = sum(c.same_outcome for c in rows)
    same_ev = sum(c.same_outcome and c.same_events for c in rows)
    both = [c for c in rows if c.same_outcome and c.same_events]
    d_tau = max((c.d_tau for c in both), default=0.0)
    d_cl = max((c.d_clearance for c in both), default=0.0)
    outcomes: dict[str, int] = {}
    for b in batch:
        outcomes[b.outcome] = outcomes.get(b.outcome, 0) + 1

    print(
        f"agreement on {n} random starts of specs/{name}.yaml (seed {seed}): the sweep's batch engine vs "
        "simulate from each start (planned from it, flown by solve_ivp)"
    )
    print(
        f"batch engine {t_batch:.1f} s wall (all at once); solve_ivp {t_ref:.1f} s wall ({workers} workers)"
    )
    print(f"outcomes of the batch engine: {outcomes}\n")
    print(
        "| starts | same outcome | same outcome and events | max Δτ (s) | max Δ clearance (m) "
        "| same nearest obstacle | same evaluations | same mode timeline | same verdict |"
    )
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    print(
        f"| {n} | {same} ({100.0 * same / n:.2f} %) | {same_ev} ({100.0 * same_ev / n:.2f} %) "
        f"| {d_tau:.2g} | {d_cl:.2g} | {sum(c.same_nearest for c in rows)} "
        f"| {sum(c.same_evaluations for c in rows)} | {sum(c.same_timeline for c in rows)} "
        f"| {sum(c.same_verdict for c in rows)} |"
    )
    bad = [c for c in rows if c.detail]
    if bad:
        print(f"\n{len(bad)} disagreements:")
        for c in bad:
            print(f"  start {list(c.start)}: {c.detail}")
    ok = same >= 0.999 * n and d_tau <= 1e-3 and d_cl <= 1e-4
    print(
        f"\nthe issue's bar (≥ 99.9 % same outcome, Δτ ≤ 1e-3 s, Δ clearance ≤ 1e-4 m): {'met' if ok else 'NOT met'}"
    )


if __name__ == "__main__":
    main()
