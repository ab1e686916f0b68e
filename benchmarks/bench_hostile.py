"""Benchmark: big hostile-but-valid inputs (issue: hostile input). Run: python benchmarks/bench_hostile.py

Reports medians, each beside a baseline measured in the same process:

* loading and validating a world of 10⁴ disjoint obstacles (YAML, schema, pairwise disjointness by sort
  and sweep), against libyaml's safe loader alone on the same text;
* Prop. 5's separation r̄ over the 10⁴ obstacles (sort and sweep), against the pairwise definition
  on 10³ of them (the quadratic loop it replaces; × 100 for 10⁴);
* compiling a 50 000-conjunct spec (parse, normalise, decompose, schedule, build, text), against
  lark's parse of the same text into a parse tree alone (what the parser did before it built the AST
  during the parse; it now does so only to word an error).

Goals: < 2 s, < 0.5 s, < 5 s. Each row gives the median CPU time and, in parentheses, the median wall
time (on a shared machine the wall time stretches with the load; the CPU time much less).
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from pathlib import Path

import yaml

from mitlnav import api
from mitlnav.io import export
from mitlnav.mitl.parser import _tree_parser
from mitlnav.world.geometry import separation


def median_time(fn, repeat: int) -> tuple[float, float]:
    """Median CPU and wall seconds of ``repeat`` calls."""
    cpu, wall = [], []
    for _ in range(repeat):
        c, t = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - t)
    return statistics.median(cpu), statistics.median(wall)


def obstacle_world(n: int) -> str:
    side = int(n**0.5) + 1
    lines = [
        'formula: "F[0, 5] A & G !O1"',
        f"workspace: {{radius: {5 * side + 40}}}",
        "start: [-3, 0]",
        "regions: {A: {center: [3, 0], radius: 0.5}}",
        "obstacles:",
    ]
    lines += [
        f"  O{i + 1}: {{center: [{10 + 3 * (i // side)}, {10 + 3 * (i % side)}], radius: 0.5}}"
        for i in range(n)
    ]
    return "\n".join(lines) + "\n"


def pairwise_separation(balls, r_w: float) -> float:
    items = list(balls.values())
    best = math.inf
    for i, a in enumerate(items):
        for b in items[i + 1 :]:
            best = min(best, (math.dist(a.center, b.center) - a.radius - b.radius) / 2.0)
    return min([best, *((r_w - math.hypot(*b.center) - b.radius) / 2.0 for b in items)])


def main() -> None:
    rows = []
    with tempfile.TemporaryDirectory() as d:
        text = obstacle_world(10_000)
        path = Path(d) / "w.yaml"
        path.write_text(text, encoding="utf-8")
        t_load = median_time(lambda: api.load_world(path), 5)
        t_yaml = median_time(lambda: yaml.load(text, Loader=yaml.CSafeLoader), 5)  # noqa: S506
        rows.append(("load + validate 10⁴ obstacles", t_load, "libyaml safe load only", t_yaml, 2.0))
        w = api.load_world(path)
        balls = {n: o.ball for n, o in w.obstacles.items()}
        t_sep = median_time(lambda: separation(balls, w.workspace_radius), 5)
        few = dict(list(balls.items())[:1000])
        t_pair = median_time(lambda: pairwise_separation(few, w.workspace_radius), 3)
        rows.append(("r̄ of 10⁴ obstacles (sweep)", t_sep, "pairwise r̄ of 10³", t_pair, 0.5))
    spec = " & ".join(["F[0, 5] A", *(f"G !O{i}" for i in range(1, 50_000))]) + "\n"

    def compile_text() -> str:
        return export.to_text(api.plan(api.parse_spec(spec)).automaton)

    _tree_parser()
    t_compile = median_time(compile_text, 3)
    t_parse = median_time(lambda: _tree_parser().parse(spec), 3)
    rows.append(("compile 50 000 conjuncts", t_compile, "lark parse tree only", t_parse, 5.0))
    print(
        "| measurement | median CPU (wall) | baseline | median CPU (wall) | ratio (CPU) | goal | met (CPU) |"
    )
    print("| --- | ---: | --- | ---: | ---: | ---: | :-: |")
    for what, (t, tw), base, (tb, tbw), goal in rows:
        print(
            f"| {what} | {t:.2f} s ({tw:.2f} s) | {base} | {tb:.2f} s ({tbw:.2f} s) | {t / tb:.2f}× | < {goal:g} s "
            f"| {'yes' if t < goal else 'NO'} |"
        )


if __name__ == "__main__":
    main()
