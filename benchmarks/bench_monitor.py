"""Benchmark: checking the paper's formula (37) on synthetic trajectories of 10^3 .. 10^6 samples.

Run: ``python benchmarks/bench_monitor.py [--sizes 1000 10000 ...] [--repeat 5] [--rtamt-max 10000]``.
Prints a markdown table (samples, mitlnav check, mitlnav robustness, rtamt, ratios): the median wall time of

* ``robustness``: :func:`mitlnav.check.monitor.robustness` of (37) at region / obstacle atoms (no task modes),
* ``check``: the whole :func:`mitlnav.check.verdict.check` (task atoms from the mode labels, Boolean interval
  sets, pessimistic / optimistic completion, the synthetic world-obstacle conjuncts, explanations),
* ``rtamt``: rtamt 0.4.10's dense-time offline monitor on the same formula and the same atom signals
  (rtamt reads them as steps, mitlnav as linear interpolation, so the values differ slightly),

with ratios. The trajectory is analytic and satisfies (37): reach A by 4 s, circle it for 3 s (task:A),
reach B, converge for 3 s (task:B), then rest; T = 30 s >= the horizon 28 s.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mitlnav.check.atoms import ball_robustness  # noqa: E402
from mitlnav.check.monitor import robustness  # noqa: E402
from mitlnav.check.signals import from_samples  # noqa: E402
from mitlnav.check.verdict import check  # noqa: E402
from mitlnav.mitl.syntax import UNBOUNDED, Always, And, Eventually, Interval, Not, Prop, Until  # noqa: E402
from mitlnav.trajectory import Trajectory  # noqa: E402
from mitlnav.world.model import Ball, Circle, Converge, Obstacle, Region, World  # noqa: E402

CENTERS = [[0, 5], [6, 3], [-6, 3], [0, -7], [6, -5], [-6, -5], [10, 0], [-10, 0], [3, -0.9], [-3, -0.9]]
RADII = [3, 2, 2, 3, 2, 2, 2, 2, 2, 2]
T_END = 30.0


def paper_world() -> World:
    """Table I: A (circle task), B (converge task) and the ten obstacles."""
    regions = {
        "A": Region("A", Ball((0.0, 0.0), 1.0), Circle(2.0, "clockwise")),
        "B": Region("B", Ball((3.0, 4.0), 2.0), Converge()),
    }
    obstacles = {
        f"O{i + 1}": Obstacle(f"O{i + 1}", Ball(tuple(map(float, c)), float(r)))
        for i, (c, r) in enumerate(zip(CENTERS, RADII, strict=True))
    }
    return World(15.0, (-4.0, 11.0), regions, obstacles)


def formula_37() -> And:
    """``F[0,25] G[0,3] B & (!B U[0,10] G[0,3] A) & G !O1 & ... & G !O10`` (paper eq. 37)."""
    a, b = Prop("A"), Prop("B")
    parts = [
        Eventually(Interval(0, 25), Always(Interval(0, 3), b)),
        Until(Not(b), Interval(0, 10), Always(Interval(0, 3), a)),
    ]
    parts += [Always(UNBOUNDED, Not(Prop(f"O{i}"))) for i in range(1, 11)]
    return And(tuple(parts))


def trajectory(n: int) -> Trajectory:
    """An analytic run of the mission on ``n`` uniform samples of [0, 30] s, with mode labels."""
    t = np.linspace(0.0, T_END, n)
    x = np.empty((n, 2))
    mode = np.empty(n, dtype=object)

    def path(mask: np.ndarray, t0: float, t1: float, pts: list[list[float]]) -> None:
        s = (t[mask] - t0) / (t1 - t0) * (len(pts) - 1)
        p = np.asarray(pts, dtype=float)
        x[mask, 0] = np.interp(s, np.arange(len(pts)), p[:, 0])
        x[mask, 1] = np.interp(s, np.arange(len(pts)), p[:, 1])

    m1 = t < 4
    path(m1, 0, 4, [[-4, 11], [-3.6, 7.6], [-3.4, 3.4], [-1.2, 1.0], [-0.999, 0.0]])
    mode[m1] = "reach:A"
    m2 = (t >= 4) & (t < 7)
    ang = math.pi - (t[m2] - 4) * 2.0 / 0.999  # clockwise at speed 2 from angle pi
    x[m2] = 0.999 * np.stack((np.cos(ang), np.sin(ang)), axis=1)
    mode[m2] = "task:A"
    end_a = 0.999 * np.array([math.cos(math.pi - 3 * 2.0 / 0.999), math.sin(math.pi - 3 * 2.0 / 0.999)])
    m3 = (t >= 7) & (t < 10)
    path(m3, 7, 10, [end_a.tolist(), [1.5, 1.2], [2.0, 2.3]])
    mode[m3] = "reach:B"
    m4 = (t >= 10) & (t < 13)
    path(m4, 10, 13, [[2.0, 2.3], [3.0, 4.0]])
    mode[m4] = "task:B"
    m5 = t >= 13
    x[m5] = [3.0, 4.0]
    mode[m5] = "done"
    return Trajectory(t, x, tuple(mode.tolist()))


def atom_samples(traj: Trajectory, world: World) -> dict[str, np.ndarray]:
    balls = {
        **{k: r.ball for k, r in world.regions.items()},
        **{k: o.ball for k, o in world.obstacles.items()},
    }
    return {k: ball_robustness(traj, b.center, b.radius) for k, b in balls.items()}


RT_TEXT = (
    "(eventually[0,25](always[0,3](B >= 0))) and ((not (B >= 0)) until[0,10] (always[0,3](A >= 0)))"
    + "".join(f" and (always (not (O{i} >= 0)))" for i in range(1, 11))
)


def time_it(fn, repeat: int) -> tuple[float, object]:  # noqa: ANN001
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000, 1_000_000])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rtamt-max", type=int, default=10_000, help="largest size also run with rtamt")
    args = ap.parse_args()
    world = paper_world()
    phi = formula_37()
    try:
        import rtamt
    except ImportError:  # pragma: no cover
        rtamt = None
    rows = []
    for n in args.sizes:
        traj = trajectory(n)
        samples = atom_samples(traj, world)
        atoms = {k: from_samples(traj.t, v) for k, v in samples.items()}
        repeat = args.repeat if n < 1_000_000 else max(3, args.repeat // 2)
        t_rob, rob = time_it(lambda: robustness(phi, atoms).at(0.0), repeat)  # noqa: B023
        t_chk, verdict = time_it(lambda: check(phi, traj, world), repeat)  # noqa: B023
        t_rt = rt_val = None
        if rtamt is not None and n <= args.rtamt_max:
            spec = rtamt.StlDenseTimeSpecification()
            for k in samples:
                spec.declare_var(k, "float")
            spec.spec = RT_TEXT
            spec.parse()
            data = [[k, np.stack((traj.t, v), axis=1).tolist()] for k, v in samples.items()]
            t_rt, out = time_it(lambda: spec.evaluate(*data), max(1, min(repeat, 3)))  # noqa: B023
            rt_val = out[0][1]
        rows.append((n, t_rob, rob, t_chk, verdict, t_rt, rt_val))
        print(f"  n = {n}: robustness {t_rob:.4f} s, check {t_chk:.4f} s, rtamt {t_rt}", file=sys.stderr)
    print(
        "| samples | mitlnav check (s) | mitlnav robustness (s) | rtamt dense (s) | rtamt / check "
        "| rtamt / robustness | ρ mitlnav | ρ rtamt | verdict |"
    )
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for n, t_rob, rob, t_chk, verdict, t_rt, rt_val in rows:
        rt = f"{t_rt:.4f}" if t_rt is not None else "—"
        r_chk = f"{t_rt / t_chk:.1f}×" if t_rt is not None else "—"
        r_rob = f"{t_rt / t_rob:.1f}×" if t_rt is not None else "—"
        rv = f"{rt_val:.6f}" if rt_val is not None else "—"
        status = {True: "satisfied", False: "violated", None: "undecided"}[verdict.satisfied]
        print(
            f"| {n:,} | {t_chk:.4f} | {t_rob:.4f} | {rt} | {r_chk} | {r_rob} | {rob:.6f} | {rv} | {status} |"
        )
    print(
        f"\nmedians of {args.repeat} runs ({max(3, args.repeat // 2)} at 10^6, at most 3 for rtamt); "
        "growth from the smallest to the largest size: "
        + (
            f"check ×{rows[-1][3] / rows[0][3]:.0f}, robustness ×{rows[-1][1] / rows[0][1]:.0f} "
            f"for ×{rows[-1][0] / rows[0][0]:.0f} samples"
            if len(rows) > 1
            else "—"
        )
    )


if __name__ == "__main__":
    main()
