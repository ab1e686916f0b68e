"""Benchmark: a sweep that flies every start with its own guidance, against a sweep of an earlier revision.

Run: python benchmarks/bench_sweep_runtime.py [--baseline REV] [--starts N] [--repeat R] [--workers K]
                                               [--world specs/paper.yaml]
     (defaults: the revision before guidance moved to run time, 10 000 starts, 3 runs each, 2 workers)

Both sweeps run as whole processes (``mitlnav sweep WORLD --starts N --workers K --json``) on the same
machine, alternately, R times each after one warm-up run each (the numba kernel's compilation is
cached); the baseline is the revision REV exported from this repository's history with ``git
archive`` into a temporary folder and imported from there, with this environment's packages. The
table gives the median wall time of each, their ratio, and what each sweep certifies: the satisfied
runs, and those of the feasible starts (not inside a set the first mode avoids, which no plan can
serve: the current sweep reports them apart as ``start_inside``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The last revision whose sweep flew the one automaton planned from the world's start.
BASELINE = "be7a97b"


def export(rev: str, into: Path) -> Path:
    """The tree of ``rev`` (git archive) under ``into``; returns its root."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    return into


def sweep(tree: Path, world: str, starts: int, workers: int) -> tuple[float, dict]:
    """One sweep as a whole process, with ``tree``'s package first on the path: (wall time, JSON)."""
    code = f"import sys; sys.path.insert(0, {str(tree)!r}); from mitlnav.cli import main; main()"
    cmd = [
        sys.executable,
        "-c",
        code,
        "sweep",
        str(tree / world),
        "--starts",
        str(starts),
        "--workers",
        str(workers),
        "--json",
    ]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=tree)
    elapsed = time.perf_counter() - t0
    if out.returncode not in (0, 1):
        raise SystemExit(f"sweep failed ({out.returncode}): {out.stderr[-2000:]}")
    return elapsed, json.loads(out.stdout)


def certified(doc: dict, inside: object) -> tuple[int, int, int]:
    """(satisfied runs, feasible runs, satisfied feasible runs) of a sweep's JSON, a start being feasible
    when ``inside(start)`` is false (the same test for both sweeps)."""
    cols = doc["columns"]
    n = sum(1 for c in cols if c.startswith("x") and c[1:].isdigit())
    ix, isat = [cols.index(f"x{k + 1}") for k in range(n)], cols.index("satisfied")
    sat = feas = feas_sat = 0
    for row in doc["rows"]:
        ok = row[isat] is True or row[isat] == "true"
        sat += ok
        if not inside([float(row[k]) for k in ix]):  # type: ignore[operator]
            feas += 1
            feas_sat += ok
    return sat, feas, feas_sat


def inside_avoided(world_path: Path):  # noqa: ANN201 - a predicate
    """The test ``start → inside a set the first mode avoids`` for the world (this checkout's planner)."""
    import math

    from mitlnav import api

    w = api.load_world(world_path)
    p = api.plan(api.spec_of_world(w), w)
    names = [n for n in p.automaton.mode(p.automaton.initial).invariant.free_of if n in w.regions]
    balls = [w.ball(n) for n in names]
    return lambda x: any(math.dist(x, b.center) <= b.radius for b in balls)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--starts", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--world", default="specs/paper.yaml")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = export(a.baseline, Path(tmp))
        trees = {"this checkout": ROOT, f"baseline {a.baseline}": base}
        times: dict[str, list[float]] = {k: [] for k in trees}
        docs: dict[str, dict] = {}
        for tree in trees.values():  # warm-up: compile (or load) the numba kernel
            sweep(tree, a.world, min(a.starts, 200), a.workers)
        for _ in range(a.repeat):
            for name, tree in trees.items():
                t, docs[name] = sweep(tree, a.world, a.starts, a.workers)
                times[name].append(t)
    med = {k: statistics.median(v) for k, v in times.items()}
    inside = inside_avoided(ROOT / a.world)
    base_name = f"baseline {a.baseline}"
    print(
        f"`{a.world}`, {a.starts} starts, {a.workers} workers, median of {a.repeat} whole-process runs each\n"
    )
    print("| sweep | wall time (median) | ratio | satisfied runs | feasible starts | satisfied of feasible |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name in trees:
        sat, feas, feas_sat = certified(docs[name], inside)
        print(
            f"| {name} | {med[name]:.1f} s | {med[name] / med[base_name]:.2f}× | {sat} / {a.starts} | {feas} | "
            f"{feas_sat} / {feas} = {100.0 * feas_sat / max(feas, 1):.2f} % |"
        )
    print("\nall runs (s):", {k: [round(x, 1) for x in v] for k, v in times.items()})


if __name__ == "__main__":
    main()
