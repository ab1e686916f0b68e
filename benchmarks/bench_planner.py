"""Study: the planner on seeded random missions of every plannable family, in 2-D and 3-D worlds.

Run: ``python benchmarks/bench_planner.py [--missions 288] [--seed 0] [--family NAME]... [--patrol-slack 1.5] [--first N]``

Each mission is a random sphere world (three regions, one to three obstacles, a free start) and a
formula of one family, with windows sized from the straight-line travel times at the default
speed limit (2 per second) times a slack factor. *Feasible* missions are built so that a plan
exists; *infeasible* ones are built to contradict themselves (a deadline no robot at the world's
explicit ``robot.max_speed`` can meet, an avoid window covering the whole visit window, a hold
that does not fit its patrol). The study checks, per family:

* every feasible mission is planned, flown to ``done`` and satisfied with robustness at least the
  world's ``margin`` (the verdict on the original formula);
* every infeasible mission is refused by the planner, before any run, with a reason;
* nothing crashes and nothing hangs (each run is watched by the simulator's watchdogs).

It prints one table (family, missions, planned, satisfied, min robustness, refused, failures) and
lists every failure with its seed, world and formula, so that it can be replayed.
"""

from __future__ import annotations

import argparse
import itertools
import math
import random
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mitlnav import api
from mitlnav.errors import MitlError, SpecError
from mitlnav.world.loader import world_from_mapping

SLACK = 3.0  # windows allow SLACK × the straight-line travel time at the default speed, plus 2 s
SPEED = 2.0  # the default speed limit (mitlnav.plan.travel.DEFAULT_MAX_SPEED)
MARGIN = 1e-3  # the world's margin (metres): the robustness every feasible mission must keep
CONTROLLER_MARGIN = 2e-3  # reaches aim at r(1 − 0.002): robustness ≥ 0.002·r ≥ MARGIN for r ≥ 1


@dataclass(frozen=True)
class Mission:
    family: str
    dim: int
    seed: int
    world: dict[str, Any]
    formula: str
    feasible: bool


@dataclass(frozen=True)
class Outcome:
    mission: Mission
    status: str  # "satisfied", "refused", or a failure: "unsatisfied", "not done", "crash", "accepted"
    robustness: float = math.nan
    detail: str = ""
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        m = self.mission
        if m.feasible:
            return self.status == "satisfied" and self.robustness >= MARGIN
        return self.status == "refused"


# -- random worlds ------------------------------------------------------------------------------------


def _free(
    rng: random.Random,
    dim: int,
    radius: float,
    placed: list[tuple[list[float], float]],
    gap: float,
    rw: float,
):
    for _ in range(2000):
        c = [rng.uniform(-rw, rw) for _ in range(dim)]
        if math.hypot(*c) + radius + gap > rw:
            continue
        if all(math.dist(c, p) >= radius + r + gap for p, r in placed):
            return c
    raise RuntimeError("could not place a ball")


def random_world(rng: random.Random, dim: int) -> dict[str, Any]:
    rw = 12.0
    placed: list[tuple[list[float], float]] = []
    regions: dict[str, Any] = {}
    tasks = {
        "A": {"circle": {"speed": 1.5, "direction": "counterclockwise"}}
        if dim == 2
        else {"converge": {"gain": 0.9}},
        "B": {"converge": {"gain": 0.9428090415820634}},
        "C": None,
    }
    for name in ("A", "B", "C"):
        r = rng.uniform(1.0, 1.5)
        c = _free(rng, dim, r, placed, 2.5, rw)
        placed.append((c, r))
        regions[name] = {"center": [round(v, 3) for v in c], "radius": round(r, 3)}
        if tasks[name] is not None:
            regions[name]["task"] = tasks[name]
    obstacles: dict[str, Any] = {}
    for i in range(rng.randint(1, 3)):
        r = rng.uniform(0.8, 1.5)
        c = _free(rng, dim, r, placed, 2.0, rw)
        placed.append((c, r))
        obstacles[f"O{i + 1}"] = {"center": [round(v, 3) for v in c], "radius": round(r, 3)}
    start = _free(rng, dim, 0.0, placed, 1.0, rw)
    return {
        "workspace": {"radius": rw},
        "start": [round(v, 3) for v in start],
        "regions": regions,
        "obstacles": obstacles,
        "margin": MARGIN,
        "controller": {"margin": CONTROLLER_MARGIN},
    }


def _t(w: dict[str, Any], a: str, b: str) -> float:
    """A window for the leg a → b: SLACK × its straight-line time at the default speed, plus 2 s."""

    def ball(n: str) -> tuple[list[float], float]:
        if n == "start":
            return w["start"], 0.0
        return w["regions"][n]["center"], w["regions"][n]["radius"]

    (ca, ra), (cb, rb) = ball(a), ball(b)
    return round(SLACK * max(0.0, math.dist(ca, cb) - ra - rb) / SPEED + 2.0, 2)


# -- the families -------------------------------------------------------------------------------------

Family = Callable[[random.Random, dict[str, Any]], tuple[str, bool]]


def reach(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    return f"F[0, {_t(w, 'start', 'A')}] A & G !C", True


def reach_hold(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    h = round(rng.uniform(1, 4), 2)
    return f"F[0, {_t(w, 'start', 'A')}] G[0, {h}] A", True


def precedence(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    b1 = _t(w, "start", "A")
    return f"(!B U[0, {b1}] G[0, 2] A) & F[0, {round(b1 + 2 + _t(w, 'A', 'B'), 2)}] B", True


def stay(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    a = _t(w, "start", "B")
    return f"G[{a}, {round(a + rng.uniform(2, 5), 2)}] B", True


def windowed_wait(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    win = round(rng.uniform(2, 8), 2)
    return f"G[0, {win}] !A & F[0, {round(win + _t(w, 'start', 'A'), 2)}] A", True


def leave(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    a = _t(w, "start", "A")
    e = round(a + rng.uniform(2, 4), 2)
    later = round(e + 2.5, 2)
    b = round(later + _t(w, "A", "B"), 2)
    return f"G[{a}, {e}] A & G[{later}, {round(b + 5, 2)}] !A & F[{later}, {b}] B", True


def exact_hold(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    # a hold longer than the entry window: planned with the exact (33) window (entry by b)
    b = _t(w, "start", "B")
    return f"F[0, {b}] G[0, {round(b + rng.uniform(1, 5), 2)}] B", True


def unordered(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    # B must come first although A's deadline is earlier in the paper's reading of (33)
    tb = _t(w, "start", "B")
    ta = round(tb + _t(w, "B", "A"), 2)
    h = round(rng.uniform(2, 6), 2)
    release = round(rng.uniform(0, 1), 2)
    return (
        f"F[{release}, {round(ta + 1, 2)}] G[0, {h}] A & F[0, {tb}] B & F[0, {round(ta + h + _t(w, 'A', 'C') + 1, 2)}] C",
        True,
    )


def disjunction(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    far = max(_t(w, "start", "A"), _t(w, "start", "B"))
    return f"F[0, {far}] (A | B) & G !C", True


def patrol(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    c = round(max(4.0, _t(w, "start", "C")), 2)
    return f"G[0, {round(rng.uniform(8, 16), 2)}] F[0, {c}] C", True


def patrol_task(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    c = round(max(6.0, _t(w, "start", "B")), 2)
    return f"G[0, {round(rng.uniform(8, 14), 2)}] F[0, {c}] G[0, {round(c / 3, 2)}] B", True


def chain(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    return f"F[0, {_t(w, 'start', 'A')}] (A & F[0, {_t(w, 'A', 'B')}] B)", True


def too_fast(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    w["robot"] = {"max_speed": SPEED}
    ta = _t(w, "start", "A")
    return f"F[0, {round(max(0.05, (ta - 2.0) / SLACK / 3), 3)}] A", False


def avoid_covers_visit(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    b = _t(w, "start", "A")
    return f"G[0, {round(b + 1, 2)}] !A & F[0, {b}] A", False


def patrol_hold_too_long(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    return "G[0, 10] F[0, 3] G[0, 4] B", False


def _gap_time(w: dict[str, Any], a: str, b: str, speed: float) -> float:
    """The straight-line gap between two balls (or the start and a ball) at ``speed``: a leg's least time."""

    def ball(n: str) -> tuple[list[float], float]:
        if n == "start":
            return w["start"], 0.0
        return w["regions"][n]["center"], w["regions"][n]["radius"]

    (ca, ra), (cb, rb) = ball(a), ball(b)
    return max(0.0, math.dist(ca, cb) - ra - rb) / speed


def _tour_sequence(rng: random.Random) -> list[str]:
    """A visiting sequence of 3 to 5 visits in which one region comes two or three times, the others
    around and between its visits (sometimes one right after another of the same region)."""
    x = rng.choice("ABC")
    others = [r for r in "ABC" if r != x]
    seq = [x] * rng.choice((2, 3))
    for _ in range(rng.randint(1, 2)):
        seq.insert(rng.randint(0, len(seq)), rng.choice(others))
    return seq


def _repeated_conjuncts(rng: random.Random, w: dict[str, Any], seq: list[str]) -> list[str]:
    """One conjunct per visit of ``seq``, each due when a robot that entered every earlier visit at its
    deadline (and held what it holds) can still make it with the study's slack: reaches (some with a
    release), holds (eq. 33), stays and precedences (eq. 35, avoiding a region not visited before)."""
    out: list[str] = []
    here, free = "start", 0.0  # where the robot is and when it is free to go, in the worst case
    for j, region in enumerate(seq):
        leg = 2.0 if region == here else _t(w, here, region)
        due = round(free + leg, 2)
        hold = round(rng.uniform(1.0, 3.0), 2)
        later = [r for r in "ABC" if r != region and r not in seq[: j + 1]]
        kinds = ["reach", "release", "hold", "stay"] + (["until", "until-hold"] if later else [])
        kind = rng.choice(kinds)
        if kind == "reach":
            out.append(f"F[0, {due}] {region}")
            free = due
        elif kind == "release":
            out.append(f"F[{round(rng.uniform(0.0, 0.8) * free, 2)}, {due}] {region}")
            free = due
        elif kind == "hold":
            out.append(f"F[0, {due}] G[0, {hold}] {region}")
            free = round(due + hold, 2)
        elif kind == "stay":
            out.append(f"G[{due}, {round(due + hold, 2)}] {region}")
            free = round(due + hold, 2)
        elif kind == "until":
            out.append(f"!{rng.choice(later)} U[0, {due}] {region}")
            free = due
        else:
            out.append(f"!{rng.choice(later)} U[0, {due}] G[0, {hold}] {region}")
            free = round(due + hold, 2)
        here = region
    return out


def repeated(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    """One region named two or three times, mixed with the others, conjuncts in any order."""
    parts = _repeated_conjuncts(rng, w, _tour_sequence(rng))
    rng.shuffle(parts)
    return " & ".join(parts), True


def repeated_infeasible(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    """A region named more than once in a mission that contradicts itself: its second visit due
    sooner than any robot at robot.max_speed gets back, two stays at once, or a stay in a window
    the region is avoided in."""
    x, o = rng.sample("ABC", 2)
    kind = rng.choice(("too fast", "two stays", "avoided stay"))
    if kind == "too fast":  # x, then o within 0.2 s of its release, then x again 0.3 s after: too soon
        w["robot"] = {"max_speed": SPEED}
        d1 = _t(w, "start", x)
        r2 = round(d1 + _t(w, x, o), 2)
        back = _gap_time(w, o, x, SPEED)
        parts = [
            f"F[0, {d1}] {x}",
            f"F[{r2}, {round(r2 + 0.2, 2)}] {o}",
            f"F[{round(r2 + 0.3, 2)}, {round(r2 + 0.3 + 0.3 * back, 2)}] {x}",
        ]
    elif kind == "two stays":
        a = _t(w, "start", x)
        parts = [
            f"G[{a}, {round(a + 4, 2)}] {x}",
            f"G[{round(a + 2, 2)}, {round(a + 6, 2)}] {o}",
            f"F[0, {round(a + 20, 2)}] {x}",
        ]
    else:
        a = _t(w, "start", x)
        parts = [
            f"G[{a}, {round(a + 4, 2)}] {x}",
            f"F[0, {round(a + 9, 2)}] G[0, 1] {x}",
            f"G[{round(a + 1, 2)}, {round(a + 2, 2)}] !{x}",
        ]
    rng.shuffle(parts)
    return " & ".join(parts), False


PATROL_SLACK = 1.5
"""A patrol tour's period: this multiple of the tour's least time at robot.max_speed (little slack)."""


def _touring(w: dict[str, Any], names: list[str], *, closed: bool) -> float:
    """The length of the shortest path that touches the balls ``names`` in order (from the start when
    not ``closed``; back to the first when ``closed``): a lower bound on any robot's way through them.
    Each touching point is moved, 50 times over, to the point of its ball nearest to the segment
    between its neighbours (on the segment where it crosses the ball)."""
    balls = [(w["regions"][n]["center"], w["regions"][n]["radius"]) for n in names]
    pts = [list(c) for c, _ in balls]
    start = w["start"]
    m = len(pts)

    def near(c: list[float], r: float, a: list[float], b: list[float] | None) -> list[float]:
        if b is None:
            q = a
        else:
            ab = [y - x for x, y in zip(a, b, strict=True)]
            den = sum(v * v for v in ab)
            t = (
                0.0
                if den == 0
                else max(0.0, min(1.0, sum((ci - ai) * v for ci, ai, v in zip(c, a, ab, strict=True)) / den))
            )
            q = [ai + t * v for ai, v in zip(a, ab, strict=True)]
        d = math.dist(q, c)
        return q if d <= r else [ci + r * (qi - ci) / d for ci, qi in zip(c, q, strict=True)]

    for _ in range(50):
        for i in range(m):
            prev = pts[(i - 1) % m] if (closed or i > 0) else start
            nxt = pts[(i + 1) % m] if (closed or i < m - 1) else None
            if closed and m == 1:
                continue
            pts[i] = near(balls[i][0], balls[i][1], prev, nxt)
    legs = [math.dist(pts[i], pts[(i + 1) % m]) for i in range(m if closed else m - 1)] if m > 1 else []
    return sum(legs) + (0.0 if closed else math.dist(start, pts[0]))


def patrol_tour(rng: random.Random, w: dict[str, Any]) -> tuple[str, bool]:
    """Two or three regions patrolled on one window, each every c seconds, at robot.max_speed 1, 2 or 3:
    c is PATROL_SLACK times the least time any robot at that speed needs (the shortest closed path
    touching the regions, in the better order, or the shortest path touching them all from the start,
    whichever is longer: :func:`_touring`)."""
    speed = float(rng.choice((1, 2, 3)))
    w["robot"] = {"max_speed": speed}
    for r in w["regions"].values():  # a circle task no faster than the robot
        if "circle" in r.get("task", {}):
            r["task"] = {"circle": {**r["task"]["circle"], "speed": round(0.5 * speed, 2)}}
    regions = rng.sample("ABC", rng.choice((2, 3)))
    best = math.inf
    for order in ([regions[0], *rest] for rest in itertools.permutations(regions[1:])):
        for first in range(len(order)):  # the way in from the start may begin anywhere on the cycle
            rotated = order[first:] + order[:first]
            least = max(_touring(w, rotated, closed=True), _touring(w, rotated, closed=False))
            best = min(best, least / speed)
    c = round(PATROL_SLACK * best, 1)
    b = round(c * rng.uniform(2.0, 4.0), 1)
    return " & ".join(f"G[0, {b}] F[0, {c}] {r}" for r in regions), True


FAMILIES: dict[str, Family] = {
    "reach": reach,
    "reach and hold (33)": reach_hold,
    "precedence (35)": precedence,
    "stay": stay,
    "windowed avoid, wait": windowed_wait,
    "stay then leave": leave,
    "exact hold window": exact_hold,
    "unordered with holds": unordered,
    "disjunction": disjunction,
    "patrol": patrol,
    "patrol with task": patrol_task,
    "anchored chain": chain,
    "infeasible: too fast": too_fast,
    "infeasible: avoid covers visit": avoid_covers_visit,
    "infeasible: patrol hold": patrol_hold_too_long,
    # issue 19: regions named more than once, patrol tours (``--first 15``: the study before them)
    "repeated regions": repeated,
    "patrol tour at max_speed": patrol_tour,
    "infeasible: repeated regions": repeated_infeasible,
}


def missions(n: int, seed: int) -> list[Mission]:
    """``n`` missions cycling through the families and alternating 2-D / 3-D worlds, seeded."""
    out: list[Mission] = []
    names = list(FAMILIES)
    for i in range(n):
        family = names[i % len(names)]
        dim = 2 if (i // len(names)) % 2 == 0 else 3
        rng = random.Random(seed * 100_003 + i)
        w = random_world(rng, dim)
        formula, feasible = FAMILIES[family](rng, w)
        out.append(Mission(family, dim, seed * 100_003 + i, {**w, "formula": formula}, formula, feasible))
    return out


def fly(m: Mission) -> Outcome:
    """Plan, simulate and check one mission; never raises."""
    started = time.perf_counter()
    try:
        world = world_from_mapping(m.world)
        spec = api.parse_spec(m.formula)
        try:
            p = api.plan(spec, world)
        except SpecError as e:
            return Outcome(m, "refused", detail=e.reason, seconds=time.perf_counter() - started)
        if not m.feasible:
            return Outcome(
                m,
                "accepted",
                detail="an infeasible mission was planned",
                seconds=time.perf_counter() - started,
            )
        r = api.run(p, world)
        v = api.check(spec, r.trajectory, world)
        took = time.perf_counter() - started
        if r.outcome != "done":
            return Outcome(m, "not done", v.robustness, r.reason, took)
        if not v.satisfied:
            bad = next((c for c in v.conjuncts if not c.satisfied), None)
            return Outcome(m, "unsatisfied", v.robustness, bad.explanation if bad else "", took)
        return Outcome(m, "satisfied", v.robustness, "", took)
    except MitlError as e:
        return Outcome(m, "crash", detail=f"{type(e).__name__}: {e}", seconds=time.perf_counter() - started)
    except Exception as e:  # noqa: BLE001 - the study reports every crash instead of stopping
        detail = f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}"
        return Outcome(m, "crash", detail=detail, seconds=time.perf_counter() - started)


def table(results: list[Outcome]) -> str:
    rows = [
        "| family | missions (2-D / 3-D) | planned | satisfied, robustness ≥ margin | least robustness | refused | failures |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for family in FAMILIES:
        rs = [r for r in results if r.mission.family == family]
        if not rs:
            continue
        d2 = sum(r.mission.dim == 2 for r in rs)
        planned = sum(r.status not in ("refused",) for r in rs)
        sat = sum(r.status == "satisfied" and r.robustness >= MARGIN for r in rs)
        robs = [r.robustness for r in rs if r.status == "satisfied"]
        least = f"{min(robs):.3g}" if robs else "–"
        refused = sum(r.status == "refused" for r in rs)
        fails = sum(not r.ok for r in rs)
        rows.append(
            f"| {family} | {len(rs)} ({d2} / {len(rs) - d2}) | {planned} | {sat} | {least} | {refused} | {fails} |"
        )
    feasible = [r for r in results if r.mission.feasible]
    infeasible = [r for r in results if not r.mission.feasible]
    rows.append(
        f"| **all** | {len(results)} | | {sum(r.ok for r in feasible)} of {len(feasible)} feasible | | "
        f"{sum(r.ok for r in infeasible)} of {len(infeasible)} infeasible | {sum(not r.ok for r in results)} |"
    )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    global PATROL_SLACK
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--missions", type=int, default=288)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--family", action="append", choices=list(FAMILIES), help="only this family (repeatable)")
    ap.add_argument(
        "--patrol-slack",
        type=float,
        default=PATROL_SLACK,
        help=f"period of a patrol tour over its least time at max_speed (default {PATROL_SLACK})",
    )
    ap.add_argument(
        "--first",
        type=int,
        metavar="N",
        help="only the first N families, drawn as a study of those alone (15: the study before issue 19)",
    )
    args = ap.parse_args(argv)
    PATROL_SLACK = args.patrol_slack
    if args.first:
        for name in list(FAMILIES)[args.first :]:
            del FAMILIES[name]
    if args.family:  # the missions of the chosen families only, drawn as in the full study
        chosen = set(args.family)
        todo = [m for m in missions(args.missions * len(FAMILIES), args.seed) if m.family in chosen][
            : args.missions
        ]
    else:
        todo = missions(args.missions, args.seed)
    started = time.perf_counter()
    results = [fly(m) for m in todo]
    print(table(results))
    slow = max(results, key=lambda r: r.seconds)
    print(
        f"\n{len(results)} missions in {time.perf_counter() - started:.1f} s "
        f"(slowest {slow.seconds:.2f} s: {slow.mission.family}, seed {slow.mission.seed})"
    )
    bad = [r for r in results if not r.ok]
    for r in bad:
        print(
            f"\nFAILED {r.mission.family} ({r.mission.dim}-D, seed {r.mission.seed}): {r.status}: {r.detail}"
        )
        print(f"  formula: {r.mission.formula}\n  world: {r.mission.world}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
