"""Benchmark: every command as a whole process, against ``python -c pass`` (docs/install.md).

Run: ``python benchmarks/bench_startup.py [--repeat N]``

For each command: the median wall time of N fresh processes (the ``mitlnav`` script of this
interpreter's environment, run from the checkout, outputs to a temporary folder), its ratio to
``python -c pass`` timed alternately with it, and which heavy libraries the command imported (a
separate run that lists them at exit). For ``simulate specs/paper.yaml`` it also times the same
command in-process (imports done, median of N runs through click's runner), the figure the
whole-process time is compared with (goal: at most 5× it).

Nothing is asserted: timings are for reading, side by side on one machine at one moment.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MITLNAV = Path(sys.executable).with_name("mitlnav")
HEAVY = (
    "lark",
    "yaml",
    "numpy",
    "networkx",
    "scipy",
    "scipy.integrate",
    "matplotlib",
    "numba",
    "pyarrow",
    "distributed",
)

#: The commands, as a user types them (``{out}``: the temporary folder).
COMMANDS: list[tuple[str, list[str], str | None]] = [
    ("mitlnav --version", ["--version"], None),
    ("mitlnav --help", ["--help"], None),
    ("mitlnav compile specs/paper.mitl", ["compile", "specs/paper.mitl"], None),
    ("mitlnav compile specs/paper.yaml", ["compile", "specs/paper.yaml"], None),
    ("mitlnav simulate specs/paper.yaml", ["simulate", "specs/paper.yaml"], None),
    ("mitlnav check specs/paper.yaml paper.csv", ["check", "specs/paper.yaml", "{out}/paper.csv"], None),
    ("mitlnav monitor specs/paper.yaml < paper.csv", ["monitor", "specs/paper.yaml"], "{out}/paper.csv"),
    (
        "mitlnav sweep specs/paper.yaml --starts 20 --workers 1",
        ["sweep", "specs/paper.yaml", "--starts", "20", "--workers", "1"],
        None,
    ),
]

_LIST_MODULES = (
    "import sys, atexit\n"
    "atexit.register(lambda: sys.stderr.write('MODULES ' + ','.join(m for m in {heavy!r} if m in sys.modules) + '\\n'))\n"
    "from mitlnav.cli import main\n"
    "sys.argv = ['mitlnav', *{args!r}]\n"
    "main()\n"
)


def _run(argv: list[str], stdin: str | None) -> float:
    began = time.perf_counter()
    with open(stdin, "rb") if stdin else open("/dev/null", "rb") as fh:
        subprocess.run(argv, cwd=ROOT, stdin=fh, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - began


def _modules(args: list[str], stdin: str | None) -> str:
    code = _LIST_MODULES.format(heavy=HEAVY, args=args)
    with open(stdin, "rb") if stdin else open("/dev/null", "rb") as fh:
        err = subprocess.run(
            [sys.executable, "-c", code], cwd=ROOT, stdin=fh, capture_output=True, text=True
        ).stderr
    line = next((x for x in err.splitlines() if x.startswith("MODULES ")), "MODULES ?")
    return line.removeprefix("MODULES ").replace(",", ", ") or "–"


def _in_process_simulate(repeat: int) -> float:
    from click.testing import CliRunner

    from mitlnav.cli import main

    runner = CliRunner()
    runner.invoke(main, ["simulate", "specs/paper.yaml"])  # imports and first-use caches
    times = []
    for _ in range(repeat):
        began = time.perf_counter()
        result = runner.invoke(main, ["simulate", "specs/paper.yaml"])
        times.append(time.perf_counter() - began)
        assert result.exit_code == 0, result.output
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="fresh processes per command (default 7)")
    opts = ap.parse_args()
    import os

    os.chdir(ROOT)
    with tempfile.TemporaryDirectory() as out:
        subprocess.run(
            [str(MITLNAV), "simulate", "specs/paper.yaml", "--trajectory", f"{out}/paper.csv"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        )
        rows = []
        for shown, args, stdin in COMMANDS:
            args = [a.format(out=out) for a in args]
            stdin = stdin.format(out=out) if stdin else None
            _run([str(MITLNAV), *args], stdin)  # warm the file cache
            cmd, base = [], []
            for _ in range(opts.repeat):  # alternately, so that both see the same machine
                cmd.append(_run([str(MITLNAV), *args], stdin))
                base.append(_run([sys.executable, "-c", "pass"], None))
            rows.append((shown, statistics.median(cmd), statistics.median(base), _modules(args, stdin)))
        inproc = _in_process_simulate(opts.repeat)
    print(
        f"| command (median of {opts.repeat} fresh processes) | wall | `python -c pass` | ratio | heavy libraries imported |"
    )
    print("| --- | ---: | ---: | ---: | --- |")
    for shown, t, b, mods in rows:
        print(f"| `{shown}` | {t * 1000:.0f} ms | {b * 1000:.0f} ms | {t / b:.1f}× | {mods} |")
    sim = next(t for shown, t, _, _ in rows if shown.startswith("mitlnav simulate"))
    print()
    print(
        f"`mitlnav simulate specs/paper.yaml`: {sim * 1000:.0f} ms as a whole process, {inproc * 1000:.0f} ms "
        f"in-process (median of {opts.repeat}, imports done): {sim / inproc:.1f}× (goal: at most 5×)"
    )


if __name__ == "__main__":
    main()
