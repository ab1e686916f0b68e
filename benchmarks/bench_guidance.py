"""Benchmark: trap-free navigation with guidance (docs/guidance.md), against the paper's field alone.

Run: python benchmarks/bench_guidance.py [--starts 200] [--worlds 100] [--worlds3d 50] [--jobs 2]
                                         [--map docs/guidance-starts.png]

1. ``specs/paper.yaml`` from ``--starts`` seeded random starts (seed 0; uniform in the workspace,
   outside every obstacle and region), planned and run with and without guidance; a table of the
   outcomes (satisfied / refused up front / failed, by cause) and a map of the starts.
2. Seeded crowded worlds (``tests/crowded.py``: a cluster of 3–6 obstacles 0.005–0.1 apart on the
   straight approach, an avoided region overlapping an obstacle), 2-D and 3-D, the same table.

Every run is checked against the original formula; "satisfied" means the verdict holds. Each run
has a wall-time watchdog of 20 s (the simulator's ``max_wall_time``); a run it stops counts as
stalled.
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

from crowded import crowded_world  # noqa: E402

from mitlnav import api  # noqa: E402
from mitlnav.errors import MitlError  # noqa: E402
from mitlnav.plan.guidance import GuidanceError  # noqa: E402

CAUSES = ("satisfied", "refused", "stalled", "deadline", "collision", "funnel", "integrator", "unsatisfied")


def paper_starts(world: api.World, count: int, seed: int = 0) -> list[tuple[float, ...]]:  # type: ignore[name-defined]
    """Uniform random starts in the workspace, outside every obstacle and region."""
    rng = np.random.default_rng(seed)
    balls = [world.ball(n) for n in world.names]
    out: list[tuple[float, ...]] = []
    r_w = world.workspace_radius
    while len(out) < count:
        p = rng.uniform(-r_w, r_w, world.dimension)
        if np.linalg.norm(p) >= r_w or any(
            np.linalg.norm(p - np.asarray(b.center)) <= b.radius for b in balls
        ):
            continue
        out.append(tuple(float(v) for v in p))
    return out


WALL = 20.0  # the simulator's wall-time watchdog for each run (s); its stop counts as "stalled"


def classify(world, guide: bool) -> tuple[str, str, int]:
    """(cause, detail, number of guided modes) of one planned, simulated and checked mission."""
    world = dataclasses.replace(world, simulation=dataclasses.replace(world.simulation, max_wall_time=WALL))
    spec = api.spec_of_world(world)
    try:
        p = api.plan(spec, world, guide=guide)
    except GuidanceError as e:
        return "refused", str(e), 0
    try:
        r = api.run(p, world)
    except MitlError as e:
        return "integrator", str(e), len(p.guidance)
    v = api.check(spec, r.trajectory, world)
    if v.satisfied:
        return "satisfied", "", len(p.guidance)
    if r.outcome == "stalled":
        return "stalled", r.reason, len(p.guidance)
    text = r.reason
    for key, cause in (("deadline", "deadline"), ("avoided set", "collision"), ("funnel", "funnel")):
        if key in text:
            return cause, text, len(p.guidance)
    return "unsatisfied", text or r.outcome, len(p.guidance)


def _paper_job(args: tuple[tuple[float, ...], bool]) -> tuple[tuple[float, ...], bool, str, str, int]:
    start, guide = args
    w = dataclasses.replace(api.load_world(ROOT / "specs" / "paper.yaml"), start=start)
    cause, detail, guided = classify(w, guide)
    return start, guide, cause, detail, guided


def _crowded_job(args: tuple[int, int, bool]) -> tuple[int, int, bool, str, str, int]:
    seed, n, guide = args
    cause, detail, guided = classify(crowded_world(seed, n), guide)
    return seed, n, guide, cause, detail, guided


def crowded_seeds(n: int, count: int) -> list[int]:
    """The first ``count`` seeds whose crowded world can be generated."""
    seeds: list[int] = []
    s = 0
    while len(seeds) < count:
        try:
            crowded_world(s, n)
            seeds.append(s)
        except RuntimeError:
            pass
        s += 1
    return seeds


def table(title: str, rows: dict[str, Counter[str]], total: int) -> str:
    cols = [c for c in CAUSES if any(r[c] for r in rows.values())]
    head = f"| {title} | " + " | ".join(cols) + " |"
    out = [head, "| --- |" + " ---: |" * len(cols)]
    for name, counts in rows.items():
        cells = [
            f"{counts[c]}" + (f" ({100 * counts[c] / total:.1f} %)" if c == "satisfied" else "") for c in cols
        ]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def draw_map(path: Path, results: list[tuple[tuple[float, ...], bool, str, str, int]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    w = api.load_world(ROOT / "specs" / "paper.yaml")
    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    ax.add_patch(Circle((0, 0), w.workspace_radius, fill=False, ec="black", lw=1.2))
    for name, ob in w.obstacles.items():
        ax.add_patch(Circle(ob.ball.center, ob.ball.radius, fc="#d9d9d9", ec="black", lw=0.8))
        ax.text(*ob.ball.center, name, ha="center", va="center", fontsize=7)
    for name, reg in w.regions.items():
        ax.add_patch(Circle(reg.ball.center, reg.ball.radius, fc="#1f4fb4", alpha=0.15, ec="#1f4fb4", lw=1.2))
        ax.text(
            *reg.ball.center, name, ha="center", va="center", fontsize=9, color="#1f4fb4", fontweight="bold"
        )
    by = {(s, g): (c, k) for s, g, c, _, k in results}
    starts = sorted({s for s, *_ in results})
    groups: dict[str, list[tuple[float, ...]]] = {}
    for s in starts:
        off, _ = by[(s, False)]
        on, k = by.get((s, True), ("?", 0))
        if on != "satisfied":
            key = f"guided run failed ({on})"
        elif k and off != "satisfied":
            key = f"guided, satisfied (paper's field alone: {off})"
        elif k:
            key = "guided, satisfied (field alone also satisfied)"
        else:
            key = "straight approach, satisfied (unchanged)"
        groups.setdefault(key, []).append(s)
    style = {
        "straight approach, satisfied (unchanged)": {"marker": "o", "color": "#2ca02c", "ms": 3.5},
        "guided, satisfied (field alone also satisfied)": {"marker": "D", "color": "#98df8a", "ms": 4},
    }
    for key, pts in sorted(groups.items()):
        arr = np.asarray(pts)
        st = style.get(
            key,
            {
                "marker": "D" if "satisfied" in key else "x",
                "color": "#ff7f0e" if "satisfied" in key else "#d62728",
                "ms": 4.5,
            },
        )
        ax.plot(
            arr[:, 0],
            arr[:, 1],
            ls="none",
            mec="black" if st["marker"] == "D" else None,
            mew=0.4,
            label=f"{key}: {len(pts)}",
            **st,
        )
    ax.set_aspect("equal")
    r = w.workspace_radius * 1.03
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_title(f"specs/paper.yaml: {len(starts)} random starts with guidance", fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), fontsize=7.5, frameon=False)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=200)
    ap.add_argument("--worlds", type=int, default=60, help="2-D crowded worlds")
    ap.add_argument("--worlds3d", type=int, default=30, help="3-D crowded worlds")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--map", type=Path, default=None, help="write the map of the paper starts here (PNG)")
    args = ap.parse_args()
    started = time.perf_counter()
    paper = api.load_world(ROOT / "specs" / "paper.yaml")
    starts = paper_starts(paper, args.starts)
    with ProcessPoolExecutor(args.jobs) as ex:
        results = list(ex.map(_paper_job, [(s, g) for s in starts for g in (False, True)], chunksize=4))
        if not starts:
            results = []
        rows = {
            "paper's field alone": Counter(c for _, g, c, _, _ in results if not g),
            "with guidance": Counter(c for _, g, c, _, _ in results if g),
        }
        guided = sum(1 for _, g, _, _, k in results if g and k)
        if starts:
            print(f"## specs/paper.yaml, {len(starts)} seeded random free starts (seed 0)\n")
            print(table("runs", rows, len(starts)))
            needed = sum(1 for s, g, c, _, k in results if not g and c != "satisfied")
            print(f"\nguided starts: {guided} (the field alone fails from {needed}); every failure:")
            for s, g, c, d, _ in results:
                if g and c != "satisfied":
                    print(f"  {np.round(s, 3).tolist()}: {c}: {d[:200]}")
        if args.map is not None and starts:
            draw_map(args.map, results)
            print(f"\nwrote {args.map}")
        for n, count in ((2, args.worlds), (3, args.worlds3d)):
            if count <= 0:
                continue
            seeds = crowded_seeds(n, count)
            res = list(ex.map(_crowded_job, [(s, n, g) for s in seeds for g in (False, True)]))
            rows = {
                "paper's field alone": Counter(c for *_, g, c, _, _ in res if not g),
                "with guidance": Counter(c for *_, g, c, _, _ in res if g),
            }
            feasible = sum(1 for *_, g, c, _, _ in res if g and c != "refused")
            ok = sum(1 for *_, g, c, _, _ in res if g and c == "satisfied")
            guided = sum(1 for *_, g, _, _, k in res if g and k)
            print(f"\n## crowded worlds, {n}-D, seeds {seeds[0]}..{seeds[-1]} ({len(seeds)} worlds)\n")
            print(table("runs", rows, len(seeds)))
            print(
                f"\nfeasible (not refused): {feasible}; satisfied among them: {ok} "
                f"({100 * ok / max(feasible, 1):.1f} %); guided worlds: {guided}"
            )
            for seed, _, g, c, d, _ in res:
                if g and c != "satisfied":
                    print(f"  seed {seed}: {c}: {d[:200]}")
    print(f"\n(total {time.perf_counter() - started:.0f} s with {args.jobs} jobs)")


if __name__ == "__main__":
    main()
