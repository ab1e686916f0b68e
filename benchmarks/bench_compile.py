"""Benchmark: compile times and start-up (issue: spec compiler). Run: python benchmarks/bench_compile.py

Reports medians over repeated runs, each beside a baseline measured in the same process/machine:

* compile of specs/paper.mitl in-process (parse → normalize → decompose → schedule → build → text),
  against parsing alone;
* compile of a generated 1000-conjunct spec (1000 timed visits with EDD order), against parsing alone;
* ``mitlnav --help`` start-up in a fresh interpreter, against ``python -c pass``;
* the scale checks the tests make without timing them: parse + normalize of 1000 conjuncts with ``let``
  bounds, Until and disjunction (tests/test_parser.py), normalize of a 5000-deep binary conjunction and of
  a flat 1000-conjunct formula (tests/test_passes.py), against parsing alone, normalizing the flat formula, one ``horizon`` pass.

Goals: < 50 ms, < 2 s, < 0.3 s; scale checks < 5 s, < 10 s, < 2 s.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

from mitlnav import api
from mitlnav.io import export
from mitlnav.mitl.parser import parse
from mitlnav.mitl.passes import horizon, normalize
from mitlnav.mitl.syntax import Always, And, Const, Eventually, Implies, Interval, Not, Or, Prop

ROOT = Path(__file__).resolve().parent.parent


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def big_spec(n: int) -> str:
    visits = " & ".join(f"F[0, {10 * (i + 1)}] G[0, 1] R{i}" for i in range(n // 2))
    avoids = " & ".join(f"G !O{i}" for i in range(n - n // 2))
    return f"{visits} & {avoids}\n"


def main() -> None:
    paper = (ROOT / "specs" / "paper.mitl").read_text()
    big = big_spec(1000)

    def compile_text(text: str) -> str:
        return export.to_text(api.plan(api.parse_spec(text)).automaton)

    compile_text(paper)  # warm the grammar cache (lark builds the LALR tables once per process)
    rows = []
    for name, text, repeat, goal in (("paper.mitl", paper, 50, 0.05), ("1000 conjuncts", big, 5, 2.0)):
        t_compile = median_time(lambda text=text: compile_text(text), repeat)
        t_parse = median_time(lambda text=text: parse(text), repeat)
        rows.append((f"compile {name}", t_compile, "parse only", t_parse, goal))
    exe = Path(sys.executable).with_name("mitlnav")
    cmd = [str(exe), "--help"] if exe.exists() else [sys.executable, "-m", "mitlnav.cli", "--help"]
    t_help = median_time(lambda: subprocess.run(cmd, check=True, capture_output=True), 9)
    t_py = median_time(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True), 9)
    rows.append(("mitlnav --help", t_help, "python -c pass", t_py, 0.3))
    lets = [f"let t{i} = {i}" for i in range(1, 1001)]
    lets += [
        f"{'&' if i > 1 else ' '} F[0, t{i} + 1] G[0, 2] (A{i} | !B{i} U[0, t{i}] C{i})"
        for i in range(1, 1001)
    ]
    let_text = "\n".join(lets)
    t_norm = median_time(lambda: normalize(parse(let_text)), 3)
    rows.append(
        (
            "parse + normalize 1000 let-bound conjuncts",
            t_norm,
            "parse only",
            median_time(lambda: parse(let_text), 3),
            5.0,
        )
    )
    leaves = [Always(Interval(0, i + 1), Not(Prop(f"p{i}"))) for i in range(5000)]
    deep = leaves[0]
    for leaf in leaves[1:]:
        deep = And((deep, leaf))
    deep = Implies(Const(True), Not(Not(deep)))
    flat = And(
        tuple(Not(Or((Prop(f"a{i}"), Eventually(Interval(0, 1), Prop(f"b{i}"))))) for i in range(1000))
    )
    t_deep = median_time(lambda: normalize(deep), 3)
    t_flat = median_time(lambda: normalize(flat), 3)
    rows.append(("normalize a 5000-deep binary conjunction", t_deep, "normalize 1000 flat", t_flat, 10.0))
    rows.append(
        (
            "normalize 1000 flat conjuncts",
            t_flat,
            "one horizon pass",
            median_time(lambda: horizon(flat), 3),
            2.0,
        )
    )
    print("| measurement | median | baseline | median | ratio | goal | met |")
    print("| --- | ---: | --- | ---: | ---: | ---: | :-: |")
    for what, t, base, tb, goal in rows:
        print(
            f"| {what} | {t * 1e3:.1f} ms | {base} | {tb * 1e3:.1f} ms | {t / tb:.1f}× | < {goal * 1e3:.0f} ms | {'yes' if t < goal else 'NO'} |"
        )


if __name__ == "__main__":
    main()
