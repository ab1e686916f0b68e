"""Patrols as a timetable: a tour of the patrolled regions, flown once per cycle.

Responsibility: ``Patrols (+ leg times) → Visits``. A patrol ``□_[a,b] ◇_[0,c] p`` holds when ``p``
is reached within c of every t in [a, b]; with a hold, ``◇_[0,c] □_[0,h] q``, when q starts h
seconds of itself within c of every t (a region with a task under G is a task atom: true where its
task runs, on closed intervals, docs/semantics.md §2). Visits k = 1 … n, each entered by ``U_k``:

* **Staying visits** (a region without a task, or with a hold task: the robot keeps its position)
  stay until ``U_k + h``. They suffice when ``U_1 ≤ a + c``, ``U_{k+1} − U_k ≤ c`` and ``U_n ≥ b``:
  for t ∈ [a, b] the robot is in p at t (t ∈ [τ_k, U_k + h]), or the next entry comes within
  τ_{k+1} − t < U_{k+1} − U_k ≤ c, or t < τ_1 ≤ U_1 ≤ a + c. (With a hold, every t′ ∈ [τ_k, U_k] starts
  h seconds of q.) A circle or converge task is run the same way without a speed limit.
* **Paced visits** (a circle or converge task, which moves the robot, under ``robot.max_speed``) run
  the task h seconds from their entry; the robot then waits where it is (a wait mode) until the
  next leg's departure time, so that leg starts near the entry point, not anywhere on the circle.
  q then holds only on [τ_k, τ_k + h], and the visits suffice when, besides ``U_1 ≤ a + c``, each is
  released at ``L_k = U_{k+1} − c − h`` (so τ_{k+1} − (τ_k + h) ≤ c) and the last at ``b − h``.

The patrols that share a clock are flown as one tour: the regions in the cyclic order of least
flight time, each once per cycle. Each leg gets a share of the cycle from the previous visit's
departure (its deadline plus its hold) to its own deadline: its least time (the straight-line gap at
the speed limit) plus part of what its flight time (:func:`~mitlnav.plan.travel.flight_time`) asks
beyond it, or the flight time and more, the same multiple for every leg and for the first leg from
the start, as large as the periods allow. Every leg then starts at a known time and has its whole
share, the count of visits is known before the run, and the last visit of each region is the first
whose deadline (or, paced, its task) reaches its b.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from mitlnav.errors import ScheduleError, UnsupportedFormula
from mitlnav.plan.bounds import At, number_text
from mitlnav.plan.decompose import MAX_PATROL_VISITS, Patrol, Visit

__all__ = ["timetable", "Tour", "Flight", "RELEASE_SHARE"]

RELEASE_SHARE = 0.9
"""A paced visit is released no later than its departure plus this share of the leg's least time,
which no robot at the speed limit beats, so the release is a guarantee that does not make it wait."""

_EXHAUSTIVE = 6
"""Up to this many patrolled regions, every cyclic order is tried; past it, nearest neighbour."""


@dataclass(frozen=True, slots=True)
class Tour:
    """One cycle of a timetable: the regions in order, their deadlines' offsets from the cycle's
    first, the cycle length s, how much time per second of flight the worst leg gets, and how long
    the robot waits in the last region of the cycle before the leg that closes it."""

    regions: tuple[str, ...]
    offsets: tuple[float, ...]
    cycle: float
    ratio: float
    idle: float = 0.0


Flight = Callable[[str | None, str, str | None, bool], float]
"""``flight(origin, goal, came, paced)``: the seconds a leg takes (``origin=None``: from the start;
``came``: the region the robot flew into ``origin`` from, None when unknown; ``paced``: origin's task
ran only h seconds before the robot waited where it was)."""


@dataclass(frozen=True, slots=True)
class _Plan:
    """What the timetable needs per region of a tour (in tour order)."""

    order: tuple[str, ...]
    holds: tuple[float, ...]
    periods: tuple[float, ...]
    starts: tuple[float, ...]
    paced: tuple[bool, ...]
    flights: tuple[float, ...]  # leg into region j, from region j − 1 (cyclic)
    least: tuple[float, ...]
    start_flight: float  # into region 0 from the start (0: not from the start)
    start_least: float


def timetable(
    patrols: Sequence[Patrol],
    flight: Flight,
    least: Flight,
    *,
    paced: Callable[[str], bool],
    refuse: bool,
    speed_text: str,
) -> tuple[tuple[Visit, ...], tuple[str, ...]]:
    """The visits of ``patrols`` (grouped by clock, one tour per group) and warnings.

    ``flight`` gives the time the planner shares out to each leg, ``least`` a lower bound on it (the
    straight-line or tangent-graph gap at the speed limit); ``paced(region)``: the region's visits
    are paced (see the module). A tour whose cycle no robot at the speed limit flies in the shortest
    period, by ``least``, is a :class:`ScheduleError` when ``refuse`` (the world's
    ``robot.max_speed``), else a warning (the default speed, which the controller does not enforce);
    ``speed_text`` names the limit (the way from the start is the order search's travel check). A
    tour that falls short only by ``flight`` is planned as well as it can be and left to the
    preflight.
    """
    visits: list[Visit] = []
    warnings: list[str] = []
    groups: dict[str | None, list[Patrol]] = {}
    for p in patrols:
        groups.setdefault(p.start.event, []).append(p)
    for clock, group in groups.items():
        members = {p.region: p for p in _by_region(group)}
        plans = [
            _plan(order, members, flight, least, paced, clock is None) for order in _orders(members, flight)
        ]
        tours = [(_shares(pl), pl) for pl in plans]
        tour, plan = max(tours, key=lambda tp: tp[0].ratio)
        why = _too_fast(plan, speed_text)
        if why and refuse:
            raise ScheduleError(
                why, span=group[0].span, hint="lengthen the periods, or raise robot.max_speed"
            )
        if why:
            warnings.append(why + "; expect a violent manoeuvre")
        visits.extend(_visits(members, plan, tour, clock, flight, least))
    return tuple(visits), tuple(warnings)


def _by_region(group: list[Patrol]) -> list[Patrol]:
    """One patrol per region: two patrols of one region become one over the union of their windows,
    with the shorter period and the longer hold (which implies both)."""
    out: dict[str, Patrol] = {}
    for p in group:
        q = out.get(p.region)
        if q is None:
            out[p.region] = p
            continue
        start = p.start if p.start.offset <= q.start.offset else q.start
        end = p.end if p.end.offset >= q.end.offset else q.end
        hold = max(p.hold, q.hold)
        brief = (p.brief or not p.hold) and (q.brief or not q.hold)
        out[p.region] = Patrol(q.id, q.region, start, end, min(p.period, q.period), hold, brief, q.span)
    return list(out.values())


def _orders(members: dict[str, Patrol], flight: Flight) -> list[tuple[str, ...]]:
    """The cyclic order of least flight time (every order up to :data:`_EXHAUSTIVE` regions, else
    nearest neighbour), in each of its rotations (the first region is the one met from the start)."""
    regions = list(members)
    m = len(regions)

    def cycle(o: Sequence[str]) -> float:
        return sum(flight(o[i - 1], o[i], o[i - 2], False) for i in range(m)) if m > 1 else 0.0

    if m <= _EXHAUSTIVE:
        best = min(
            ((regions[0], *rest) for rest in itertools.permutations(regions[1:])), key=lambda o: (cycle(o), o)
        )
    else:
        order = [regions[0]]
        while len(order) < m:
            here = order[-1]
            order.append(min(sorted(set(regions) - set(order)), key=lambda r: flight(here, r, None, False)))
        best = tuple(order)
    return [best[i:] + best[:i] for i in range(m)]


def _plan(
    order: tuple[str, ...],
    members: dict[str, Patrol],
    flight: Flight,
    least: Flight,
    paced: Callable[[str], bool],
    from_start: bool,
) -> _Plan:
    m = len(order)
    ps = [members[r] for r in order]
    pace = tuple(m > 1 and paced(r) and p.hold > 0 for r, p in zip(order, ps, strict=True))
    if m == 1:
        flights: tuple[float, ...] = (0.0,)
        lows: tuple[float, ...] = (0.0,)
    else:
        tour = [flight(order[j - 1], order[j], order[j - 2], pace[j - 1]) for j in range(m)]
        if from_start:  # the first cycle enters the first region from the start, not from the last
            tour[1] = max(tour[1], flight(order[0], order[1], "start", pace[0]))
        flights = tuple(tour)
        lows = tuple(least(order[j - 1], order[j], None, False) for j in range(m))
    return _Plan(
        order,
        tuple(p.hold for p in ps),
        tuple(p.period for p in ps),
        tuple(p.start.offset for p in ps),
        pace,
        flights,
        lows,
        flight(None, order[0], None, False) if from_start else 0.0,
        least(None, order[0], None, False) if from_start else 0.0,
    )


def _share(lo: float, f: float, x: float) -> float:
    """A leg's share for the knob x: for x ≤ 1 from its least time (x = 0) to its flight time (x = 1),
    past 1 the flight time times x."""
    return lo + x * (f - lo) if x <= 1.0 else x * f


def _legs(plan: _Plan, x: float) -> list[float]:
    return [_share(lo, f, x) for lo, f in zip(plan.least, plan.flights, strict=True)]


def _offsets(plan: _Plan, shares: Sequence[float]) -> list[float]:
    out = [0.0]
    for j in range(1, len(plan.order)):
        out.append(out[-1] + plan.holds[j - 1] + shares[j])
    return out


def _first(plan: _Plan, offsets: Sequence[float]) -> float:
    """The first deadline of the tour's first region: as late as every region's first visit allows
    (U ≤ a + c)."""
    return min(a + c - o for a, c, o in zip(plan.starts, plan.periods, offsets, strict=True))


def _room(plan: _Plan, shares: Sequence[float], start: float) -> float:
    """How much the periods leave over with these shares (negative: they do not fit): each region's
    consecutive deadlines s apart at most c (staying visits), or s + σ − 0.9·least at most c + h
    (paced ones, released after the leg into them), and ``start`` seconds from the start to the
    first deadline."""
    s = sum(plan.holds) + sum(shares)
    room = math.inf
    for j in range(len(plan.order)):
        if plan.paced[j]:
            room = min(room, plan.periods[j] + plan.holds[j] - s - shares[j] + RELEASE_SHARE * plan.least[j])
        else:
            room = min(room, plan.periods[j] - s)
    if plan.start_flight > 0:
        room = min(room, _first(plan, _offsets(plan, shares)) - start)
    return room


def _fits(plan: _Plan, x: float) -> float:
    return _room(plan, _legs(plan, x), _share(plan.start_least, plan.start_flight, x))


_SHARE_CAP = 1.5
"""With paced visits, legs get at most this multiple of their flight time; the rest of the period is
spent waiting before the leg that closes the cycle (a longer leg into a paced visit would lengthen
its release window and shorten the cycle the periods allow, so more visits)."""


def _shares(plan: _Plan) -> Tour:
    """The largest knob x (bisection) whose shares, the first leg from the start's included, fit the
    periods (at most :data:`_SHARE_CAP` with paced visits); what is left over goes to the leg that
    closes the cycle (it moves neither the first deadline nor the other legs), or, when that leg ends
    in a paced visit, to a wait before it."""
    m = len(plan.order)
    if m == 1:  # one region, visited every period: the robot just stays
        return Tour(plan.order, (0.0,), plan.periods[0], math.inf)
    lo, hi = 0.0, 1.0
    while _fits(plan, hi) >= 0 and hi < 1e6:
        lo, hi = hi, 2.0 * hi
    if _fits(plan, lo) < 0:
        hi = 0.0
    for _ in range(60):
        mid = (lo + hi) / 2.0
        if _fits(plan, mid) >= 0:
            lo = mid
        else:
            hi = mid
    if any(plan.paced):
        lo = min(lo, _SHARE_CAP)
    shares = _legs(plan, lo)
    extra = _room(plan, shares, _share(plan.start_least, plan.start_flight, lo))
    idle = 0.0
    if extra > 0 and math.isfinite(extra):
        if plan.paced[0]:
            idle = extra
        else:
            shares[0] += extra
    offsets = _offsets(plan, shares)
    ratios = [x / f for x, f in zip(shares, plan.flights, strict=True) if f > 0]
    if plan.start_flight > 0:
        ratios.append(_first(plan, offsets) / plan.start_flight)
    cycle = sum(plan.holds) + sum(shares) + idle
    return Tour(plan.order, tuple(offsets), cycle, min(ratios, default=math.inf), idle)


def _too_fast(plan: _Plan, speed_text: str) -> str:
    """Why no robot at the speed limit can fly the tour, or ``""``: its least times and holds per cycle
    exceed the shortest period. (The way from the start is the scheduler's travel check; a tour that
    only this timetable cannot fit is planned as well as it can be and left to the preflight walk.)"""
    holds = sum(plan.holds)
    period = min(plan.periods)
    if len(plan.order) > 1 and sum(plan.least) + holds > period:
        loop = " → ".join((*plan.order, plan.order[0]))
        return (
            f"a tour {loop} needs at least {sum(plan.least):.3g} s of flight"
            + (f" and {holds:.3g} s in the regions" if holds > 0 else "")
            + f" per cycle at {speed_text}, more than the shortest period {number_text(period)} s"
        )
    return ""


def _visits(
    members: dict[str, Patrol], plan: _Plan, tour: Tour, clock: str | None, flight: Flight, least: Flight
) -> list[Visit]:
    """The timetable's visits, region by region: deadlines U = U₁ + o_i + k·s from the first at or
    after a to the first that reaches b; then, in the order of their deadlines, each paced visit's
    release and the departure (``go``) of the visit after it."""
    s = tour.cycle
    first = _first(plan, tour.offsets)
    out: list[Visit] = []
    for j, (r, o) in enumerate(zip(tour.regions, tour.offsets, strict=True)):
        p = members[r]
        a, b, c, h = p.start.offset, p.end.offset, p.period, p.hold
        lo = first + o
        k = max(0, math.ceil((a - lo) / s - 1e-9))
        reach = b - h if plan.paced[j] else b  # a paced visit's task must reach b
        deadlines: list[float] = []
        while True:
            u = lo + k * s
            if u >= reach + (min(0.01 * s, 0.25) if plan.paced[j] else -1e-9 * max(1.0, abs(b))):
                deadlines.append(max(u, reach))
                break
            deadlines.append(u)
            k += 1
            if len(deadlines) >= MAX_PATROL_VISITS:
                raise UnsupportedFormula(
                    f"this patrol of {r} needs more than {MAX_PATROL_VISITS} visits on its timetable",
                    span=p.span,
                    hint="shorten G's window or lengthen F's",
                )
        horizon = b + c + (0.0 if p.brief else h)
        for i, u in enumerate(deadlines):
            vid = f"{p.id}.{i + 1}"
            if plan.paced[j]:
                release = reach if i == len(deadlines) - 1 else deadlines[i + 1] - c - h
                releases = (At(max(release, 0.0), clock),)
                out.append(Visit(vid, r, releases, At(u, clock), At(h, vid), "patrol", p.span))
            else:
                stay = u + h + (tour.idle if j == len(tour.regions) - 1 else 0.0)
                end = min(stay, max(horizon, u))  # a task atom's brief task ends by the horizon
                out.append(Visit(vid, r, (At(0.0, clock),), At(u, clock), At(end, clock), "patrol", p.span))
    out.sort(key=lambda v: v.deadline.offset)
    last = {max((v for v in out if v.region == r), key=lambda v: v.deadline.offset).id for r in members}
    for i, v in enumerate(out):
        prev = out[i - 1] if i else None
        goes: list[float] = []
        if prev is not None and prev.hold_end is not None and prev.hold_end.event == prev.id:
            idle = tour.idle if prev.region == tour.regions[-1] else 0.0
            goes.append(prev.deadline.offset + prev.hold_end.offset + idle)  # after a paced visit: at U + h
        if v.releases[0].offset > 0:  # paced: leave late enough not to wait (and drift) in it
            origin = prev.region if prev is not None else None
            late = v.releases[0].offset - RELEASE_SHARE * least(origin, v.region, None, False)
            # a last visit, released at b − h, only where the leg still has its flight time after it
            if v.id not in last or v.deadline.offset - late >= flight(origin, v.region, None, False):
                goes.append(late)
        go = max(goes, default=0.0)
        if go > 0:
            out[i] = replace(v, go=(At(go, clock),))
    return out
