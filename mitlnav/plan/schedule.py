"""Scheduling of the decomposed tasks: precedence DAG, earliest-deadline order, event-anchored windows.

Responsibility: ``Decomposition (+ World) → Schedule``. Builds a DAG of visits whose edges
are the precedences the formula implies (a window anchored to another visit's τ; a region avoided
until another visit's τ, eq. 35), places every visit of a region against that region's own avoid
windows ``□_[a,b] ¬p`` (after the window, with a wait, when its deadline allows; otherwise before
it, with time to leave), searches the visiting order (:mod:`mitlnav.plan.order`: branch and bound
with earliest-deadline-first as the first incumbent), renames the events τ1, τ2, … in that order,
and checks consistency: cycles, a hold longer than its window, deadlines that contradict each
other, an avoided region that must be visited, and legs no robot at the speed limit can fly in
the time they have (:mod:`mitlnav.plan.travel`; refused with the world's ``robot.max_speed``,
warned about with the default speed). The timing checks are necessary conditions: travel is
bounded below by straight-line distance, not by the path around obstacles.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING

from mitlnav.errors import ScheduleError
from mitlnav.frozen import FrozenDict
from mitlnav.plan.bounds import At, number_text
from mitlnav.plan.decompose import Avoid, Decomposition, Visit
from mitlnav.plan.merge import Merge, meet, merge_visits
from mitlnav.plan.order import OrderProblem, OrderResult, OrderSearch, branch_and_bound
from mitlnav.plan.patrol import timetable
from mitlnav.plan.travel import after_task, flight_time, leave_time, leg, speed_limit
from mitlnav.world.model import Circle, Converge, World

if TYPE_CHECKING:  # networkx loads only when ``Schedule.dag`` is asked for
    import networkx as nx

__all__ = ["Schedule", "schedule", "Timing"]

_MEMO_SIZE = 4  # forward rows and backward columns kept by Schedule.separation


@dataclass(frozen=True, slots=True)
class Timing:
    """Earliest and latest possible times of one event τᵢ (zero travel time; deadlines met)."""

    earliest: float
    latest: float


@dataclass(frozen=True)
class Schedule:
    """Visits in execution order with events named ``tau1…tauk``, the avoids, and the precedence DAG.

    Attributes
    ----------
    visits : tuple of Visit
        In order; ``visits[i].id == f"tau{i+1}"``.
    avoids : tuple of Avoid
        With event references renamed.
    precedences : tuple of (u, v, why)
        The DAG's edges between event names: v's visit comes after u's; ``why`` is ``"anchor"``
        (v's window is anchored to u's τ) or ``"precedence"`` (eq. 35).
    timing : mapping event -> Timing
        Earliest / latest entry times, used to decide which avoids are active in which mode.
    warnings : tuple of str
        Legs faster than the default speed limit; an order found by a heuristic, not proven best.
    merged : tuple of Merge
        Visits another visit serves (:mod:`mitlnav.plan.merge`), ``kept`` and their bounds renamed.
    moved : tuple of (event, At)
        Visits whose deadline was moved earlier to leave the next leg time, with the deadline their
        conjunct gives.

    Derived on construction (read-only, not compared): ``positions`` (event -> index in ``visits``),
    ``origin_separations`` (:meth:`separation` from time 0), ``permanent_avoids`` (regions avoided on [0, ∞), in every mode) and
    ``windowed_avoids`` (the others).
    """

    visits: tuple[Visit, ...]
    avoids: tuple[Avoid, ...]
    precedences: tuple[tuple[str, str, str], ...]
    timing: Mapping[str, Timing]
    warnings: tuple[str, ...] = ()
    merged: tuple[Merge, ...] = ()
    moved: tuple[tuple[str, At], ...] = ()
    positions: Mapping[str, int] = field(init=False, repr=False, compare=False)
    origin_separations: Mapping[str, float] = field(init=False, repr=False, compare=False)
    permanent_avoids: tuple[str, ...] = field(init=False, repr=False, compare=False)
    windowed_avoids: tuple[Avoid, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        forever = [a.start == At(0.0) and a.end.is_infinite for a in self.avoids]
        object.__setattr__(self, "timing", FrozenDict(self.timing))
        object.__setattr__(
            self, "permanent_avoids", tuple(a.region for a, f in zip(self.avoids, forever, strict=True) if f)
        )
        object.__setattr__(
            self, "windowed_avoids", tuple(a for a, f in zip(self.avoids, forever, strict=True) if not f)
        )
        object.__setattr__(self, "positions", FrozenDict({v.id: i for i, v in enumerate(self.visits)}))
        object.__setattr__(self, "origin_separations", FrozenDict(self._forward(None, 0, len(self.visits))))

    @cached_property
    def dag(self) -> nx.DiGraph[str]:
        """The precedence DAG as a frozen ``networkx.DiGraph`` (nodes: event names with attribute ``visit``).

        Built on first access only (so that planning does not load networkx); copy it to change it.
        """
        import networkx as nx

        g: nx.DiGraph[str] = nx.DiGraph()
        for i, v in enumerate(self.visits):
            g.add_node(v.id, visit=v, index=i)
        for u, v2, why in self.precedences:
            g.add_edge(u, v2, why=why)
        frozen: nx.DiGraph[str] = nx.freeze(g)
        return frozen

    def earliest(self, b: At) -> float:
        """Earliest absolute value of a bound."""
        return b.offset + (self.timing[b.event].earliest if b.event else 0.0)

    def latest(self, b: At) -> float:
        """Latest absolute value of a bound."""
        return b.offset + (self.timing[b.event].latest if b.event else 0.0)

    def end_of(self, v: Visit) -> At:
        """When the visit's hold ends (its entry τ when there is no hold)."""
        return v.hold_end if v.hold_end is not None else At(0.0, v.id)

    def surely_before(self, a: At, b: At) -> bool:
        """Whether ``a ≤ b`` in every run that follows the schedule.

        Same event: compare offsets. Otherwise use the guaranteed separation of the two events
        (an entry τᵢ comes after each of its release bounds and after the previous visit's end),
        then fall back to earliest/latest times.
        """
        if a.event == b.event:
            return a.offset <= b.offset
        if b.event is not None and a.offset <= b.offset + self.separation(a.event, b.event):
            return True
        return self.latest(a) <= self.earliest(b)

    def separation(self, first: str | None, second: str) -> float:
        """The largest c with ``τ_second ≥ τ_first + c`` in every run (``first=None``: absolute time 0).

        A longest path over the difference constraints given by :meth:`lower_bounds` (``-inf`` when no
        chain of bounds links the two). Bounds only look back in schedule order, so the path runs
        forward from ``first`` to ``second``; from time 0 it is the table ``origin_separations``, built
        on construction, otherwise one forward pass over the visits between the two.
        """
        if first is None:
            return self.origin_separations.get(second, -math.inf)
        i, j = self.positions.get(first), self.positions.get(second)
        if i is None or j is None or j <= i:
            return -math.inf
        rows, columns = self._separation_memo
        row = rows.get(first)
        if row is not None:
            rows.move_to_end(first)
            return row.get(second, -math.inf)
        column = columns.get(second)
        if column is not None:
            columns.move_to_end(second)
            return column[i]
        # A miss: one forward pass (every later second) and one backward pass (every earlier first),
        # since the automaton asks about every (mode, avoid window) pair with one end fixed per mode.
        rows[first] = row = self._forward(first, i + 1, len(self.visits))
        columns[second] = self._backward(j)
        for memo in (rows, columns):
            while len(memo) > _MEMO_SIZE:
                memo.popitem(last=False)
        return row.get(second, -math.inf)

    @cached_property
    def _separation_memo(self) -> tuple[OrderedDict[str, dict[str, float]], OrderedDict[str, list[float]]]:
        """The last few forward rows (by first event) and backward columns (by second) of :meth:`separation`.

        Derived data, filled on use and bounded in size; without it n avoid windows cost O(n³) time,
        with an unbounded memo O(n²) memory.
        """
        return OrderedDict(), OrderedDict()

    @cached_property
    def _successors(self) -> tuple[tuple[tuple[int, float], ...], ...]:
        """For each position i, the ``(k, c)`` of every lower bound ``τ_k ≥ τ_i + c`` with ``k > i``."""
        out: list[list[tuple[int, float]]] = [[] for _ in self.visits]
        for k in range(len(self.visits)):
            for lb in self._lower_bounds_at(k):
                i = self.positions.get(lb.event) if lb.event is not None else None
                if i is not None and i < k:
                    out[i].append((k, lb.offset))
        return tuple(tuple(x) for x in out)

    def _backward(self, j: int) -> list[float]:
        """``separation(v, visits[j])`` for every visit ``v`` at a position before ``j`` (by position)."""
        column = [-math.inf] * (j + 1)
        column[j] = 0.0
        successors = self._successors
        for u in range(j - 1, -1, -1):
            best = -math.inf
            for k, c in successors[u]:
                if k <= j and column[k] + c > best:
                    best = column[k] + c
            column[u] = best
        return column

    def _forward(self, first: str | None, lo: int, hi: int) -> dict[str, float]:
        """``separation(first, v)`` for the visits ``v`` at positions ``lo ≤ i < hi``."""
        row: dict[str, float] = {}
        for i in range(lo, hi):
            best = -math.inf
            for lb in self._lower_bounds_at(i):
                if lb.event == first:
                    best = max(best, lb.offset)
                elif lb.event is not None and lb.event in row:
                    best = max(best, row[lb.event] + lb.offset)
            row[self.visits[i].id] = best
        return row

    def lower_bounds(self, event: str) -> tuple[At, ...]:
        """Bounds that the entry time ``event`` is never below: its releases, the ends of the avoid
        windows it waits out (``go``) and the previous visit's end."""
        return self._lower_bounds_at(self.positions[event])

    def _lower_bounds_at(self, i: int) -> tuple[At, ...]:
        v = self.visits[i]
        prev = (self.end_of(self.visits[i - 1]),) if i > 0 else ()
        return tuple(v.releases) + tuple(v.go) + prev


def _rename(b: At, names: Mapping[str, str]) -> At:
    return b if b.event is None else At(b.offset, names[b.event], b.text)


def schedule(
    d: Decomposition,
    *,
    world: World | None = None,
    order: OrderSearch = branch_and_bound,
) -> Schedule:
    """Order the visits and anchor their windows (Section IV-D; docs/design.md §5).

    The steps, each a function of its own: the precedence DAG (:func:`_precedences`, refused when
    cyclic by :func:`_refuse_cycles`), the visits placed against their region's avoid windows
    (:func:`_place_against_windows`), the visiting order (:func:`_search_order`), the legs no robot
    can fly in time (:func:`_leg_findings`), the events renamed τ1, τ2, … in that order
    (:func:`_renamed`), and the avoids checked against the visits (:func:`_check_avoid_conflicts`).

    Parameters
    ----------
    d : Decomposition
    world : World, optional
        For travel-time bounds (the speed limit and the sets' geometry); without it travel is free.
    order : OrderSearch
        The visiting-order search (default: branch and bound, EDD as the first incumbent).

    Raises
    ------
    ScheduleError
        On a cycle of precedences, contradictory deadlines, a region both visited and avoided at
        the same time, or (with the world's ``robot.max_speed``) a leg too fast for the robot; the
        error points at the conjunct concerned.
    """
    d, merged, warnings = _tasks(d, world)
    index = {v.id: i for i, v in enumerate(d.visits)}
    edges, released = _precedences(d)
    succ = _refuse_cycles(d.visits, edges)
    edges, succ = _same_region_order(d.visits, edges, succ)
    visits = {
        v.id: replace(v, releases=v.releases + tuple(released[v.id])) if v.id in released else v
        for v in d.visits
    }
    topo = _topological(list(visits), succ, lambda vid: (0.0, index[vid]))
    visits = _place_against_windows(visits, d.avoids, _latest_guess(visits, topo), world)
    found, problem = _search_order(visits, index, edges, succ, topo, world, order)
    warnings += ([found.note] if found.note else []) + _leg_findings(problem, visits, found.order, world)
    ordered, avoids, edges, merged = _merge_neighbours(
        tuple(visits[vid] for vid in found.order), d.avoids, edges, merged
    )
    visits = {v.id: v for v in ordered}
    ordered = _leave_time(ordered, world)
    moved = tuple((v.id, visits[v.id].deadline) for v in ordered if v.deadline != visits[v.id].deadline)
    s = _renamed(ordered, avoids, edges, tuple(warnings), merged, moved)
    _check_avoid_conflicts(s)
    return s


def _tasks(d: Decomposition, world: World | None) -> tuple[Decomposition, tuple[Merge, ...], list[str]]:
    """The decomposition with its patrols turned into visits (a timetable, :mod:`mitlnav.plan.patrol`)
    and the visits that another visit of their region serves merged into it (:mod:`mitlnav.plan.merge`),
    with what was merged and the timetable's warnings."""
    patrol_visits: tuple[Visit, ...] = ()
    warnings: tuple[str, ...] = ()
    if d.patrols:
        speed = speed_limit(world)
        limit = (
            f"robot.max_speed = {speed.value:g}" if speed.explicit else f"the default speed {speed.value:g}"
        )
        travel = _Travel(world)
        patrol_visits, warnings = timetable(
            d.patrols,
            lambda origin, goal, came, paced: _WALK_MARGIN * _tour_flight(world, origin, goal, came, paced),
            lambda origin, goal, came, paced: travel(origin, goal),
            paced=lambda region: (
                speed.explicit and world is not None and after_task(world, region) != "entry"
            ),
            refuse=speed.explicit and world is not None,
            speed_text=limit,
        )
    visits, avoids, merged = merge_visits(d.visits + patrol_visits, d.avoids)
    return Decomposition(visits, avoids), merged, list(warnings)


def _merge_neighbours(
    ordered: tuple[Visit, ...],
    avoids: tuple[Avoid, ...],
    edges: dict[tuple[str, str], str],
    merged: tuple[Merge, ...],
) -> tuple[tuple[Visit, ...], tuple[Avoid, ...], dict[tuple[str, str], str], tuple[Merge, ...]]:
    """Two visits of one region next to each other in the order become one where one entry can serve
    both (:func:`~mitlnav.plan.merge.meet`): the robot is there already, and a second visit would
    only stop and restart its task. Bounds on the second one's event are renamed the first's."""
    out = list(ordered)
    made: list[Merge] = []
    i = 0
    while i + 1 < len(out):
        a, b = out[i], out[i + 1]
        m = meet(a, b, needed=False) if a.region == b.region else None
        if m is None or any(x.event == b.id for x in (*a.releases, a.deadline)):
            i += 1
            continue
        why = "the order puts it right after this visit of its region, and one entry serves both"
        made.append(Merge(a.id, b, "meet", why))
        rest, avoids_list = _rename_all([m, *out[i + 2 :]], list(avoids), b.id, a.id)
        out = [*out[:i], *rest]
        avoids = tuple(avoids_list)
        edges = {(u if u != b.id else a.id, w if w != b.id else a.id): why_ for (u, w), why_ in edges.items()}
        edges = {k: v for k, v in edges.items() if k[0] != k[1]}
    return tuple(out), avoids, edges, merged + tuple(made)


def _rename_all(
    visits: list[Visit], avoids: list[Avoid], old: str, new: str
) -> tuple[list[Visit], list[Avoid]]:
    def ren(b: At) -> At:
        return At(b.offset, new, b.text) if b.event == old else b

    vs = [
        replace(
            v,
            releases=tuple(dict.fromkeys(ren(b) for b in v.releases if not (v.id == new and b.event == old))),
            deadline=ren(v.deadline),
            hold_end=None if v.hold_end is None else ren(v.hold_end),
            go=tuple(ren(b) for b in v.go),
        )
        for v in visits
    ]
    return vs, [replace(a, start=ren(a.start), end=ren(a.end)) for a in avoids]


def _tour_flight(world: World | None, origin: str | None, goal: str, came: str | None, paced: bool) -> float:
    """A patrol tour's leg (:func:`~mitlnav.plan.travel.flight_time`), from where the visit before
    left the robot: its entry point (no task, or a hold task), on the way to the centre (a converge
    task), anywhere on its circle (a circle task run to the deadline) or near the entry point (one
    run briefly, ``paced``, the robot then waiting where it is)."""
    if world is None or origin is None or came is None:
        return flight_time(world, origin, goal)
    where = after_task(world, origin)
    if where == "anywhere" and not paced:
        return flight_time(world, origin, goal)
    task = world.regions[origin].task
    if not paced:
        return flight_time(world, origin, goal, entered_from=came, drift=where == "centre")
    spread = 0.0
    if isinstance(task, Circle):  # along its circle
        spread = task.speed * _BRIEF_TASK
    elif isinstance(task, Converge):  # toward the centre, at most k√r
        spread = task.gain * math.sqrt(world.ball(origin).radius) * _BRIEF_TASK
    return flight_time(world, origin, goal, entered_from=came, spread=spread)


_WALK_MARGIN = 1.04
"""A tour's legs are shared out at this multiple of their flight time: the preflight walk also counts
where in the previous ball the robot may be and how u_γ slows as it closes in (a few per cent)."""

_BRIEF_TASK = 0.25
"""The longest brief task of a patrol visit (mitlnav.plan.decompose: min(c/20, 0.25) seconds)."""


def _same_region_order(
    visits: tuple[Visit, ...], edges: dict[tuple[str, str], str], succ: dict[str, list[str]]
) -> tuple[dict[tuple[str, str], str], dict[str, list[str]]]:
    """Visits of one region in the order of their windows (``window``): the robot never serves a later
    window first while an earlier one waits (the funnel of the later one would aim at its deadline).

    Compared on one clock only (absolute time, or the same event): by deadline, then release, then
    appearance. An edge that would close a cycle with the other precedences is left out.
    """
    edges, succ = dict(edges), {k: list(v) for k, v in succ.items()}
    groups: dict[tuple[str, str | None], list[tuple[float, float, int, str]]] = {}
    for i, v in enumerate(visits):
        clock = v.deadline.event
        if clock == v.id or any(b.event != clock for b in v.releases):
            continue
        release = max((b.offset for b in v.releases), default=0.0)
        groups.setdefault((v.region, clock), []).append((v.deadline.offset, release, i, v.id))
    for members in groups.values():
        members.sort()
        for (*_, u), (*_, w) in itertools.pairwise(members):
            if (u, w) in edges or _reaches(succ, w, u):
                continue
            edges[(u, w)] = "window"
            succ[u].append(w)
    return edges, succ


def _reaches(succ: Mapping[str, list[str]], a: str, b: str) -> bool:
    """Whether ``b`` can be reached from ``a`` along the edges."""
    seen, stack = {a}, [a]
    while stack:
        for w in succ[stack.pop()]:
            if w == b:
                return True
            if w not in seen:
                seen.add(w)
                stack.append(w)
    return False


_TARGET_SHARE = 1.5
"""A leg is given up to this multiple of its flight time when an earlier deadline makes room for it."""
_NEAR_SHARE = 0.9
"""A leg into another region is left as it is when it has at least this share of its flight time."""
_FLOOR_SHARE = 1.1
"""An earlier visit keeps at least this multiple of its own flight time when its deadline moves."""


def _leave_time(ordered: tuple[Visit, ...], world: World | None) -> tuple[Visit, ...]:
    """Move a visit's absolute deadline earlier where the next visit would otherwise be left too
    little time.

    u_γ's funnel (eqs. 6–9) spreads a leg over the time to its deadline, so a visit that enters late
    leaves the next one no time: a visit of the same region after a hold may be due before the hold
    ends, and a visit placed before one due sooner (a shorter tour, ◇[0,32.8] A before ◇[0,18.04] B)
    would be flown to its own later deadline, and the next reach would begin too late. Where the
    next leg would have less than its flight time T_{k+1} if visit k came at its deadline (within one
    region, :data:`~mitlnav.plan.travel.MIN_LEG`), walking the order backward, visit k's absolute
    deadline becomes at most
    ``d_{k+1} − h_k − 1.5·T_{k+1}`` (T: :func:`~mitlnav.plan.travel.flight_time`,
    d_{k+1} the next deadline, h_k visit k's hold), never less than the latest start of its own leg
    plus 1.1·T_k with the deadlines as they were, and never below the next visit's release (waiting
    for it gains nothing). A visit of another region than the next is moved only where the next leg
    would be short by more than a tenth of T_{k+1} (:data:`_NEAR_SHARE`): T is an estimate, and moving
    a visit whose own leg is guided through via-points (which need more than 1.1·T) for a shortfall
    within that error only moves a refusal to its own leg. Only tightened, so a run that meets the new deadlines meets the old.
    Deadlines anchored at an event, and visits that end at a fixed time (stays), are left as they
    are; so is everything without a world.
    """
    if world is None or len(ordered) < 2:
        return ordered
    flights = [_flight(world, ordered, k) for k in range(len(ordered))]
    starts = _latest_starts(ordered)
    out = list(ordered)
    for k in range(len(out) - 2, -1, -1):
        v, nxt = out[k], out[k + 1]
        if v.deadline.event is not None or nxt.deadline.event is not None:
            continue
        hold = v.hold_length
        if v.hold_end is not None and hold is None:
            continue  # a stay: its end is fixed
        hold = hold or 0.0
        release = max((b.offset for b in (*nxt.releases, *nxt.go) if b.event is None), default=0.0)
        left = nxt.deadline.offset - max(v.deadline.offset + hold, release)
        if left >= flights[k + 1]:
            continue  # the next leg has its flight time even when this visit comes at its deadline
        if v.region != nxt.region and left >= _NEAR_SHARE * flights[k + 1]:
            continue  # short by less than the flight time's own error: the walk judges it
        need = max(nxt.deadline.offset - _TARGET_SHARE * flights[k + 1], release) - hold
        floor = starts[k] + _FLOOR_SHARE * flights[k]
        cap = max(need, floor)
        cap = math.floor(cap * 100.0) / 100.0  # a readable bound, only ever earlier
        if cap < v.deadline.offset:
            out[k] = replace(v, deadline=At(cap))
    return tuple(out)


def _flight(world: World, ordered: tuple[Visit, ...], k: int) -> float:
    """The flight time of the leg into ``ordered[k]`` (:func:`~mitlnav.plan.travel.flight_time`): from
    where the visit before it left the robot (its entry point, on the way to the centre after a
    converge task or a wait for a release, anywhere after a circle task)."""
    if k == 0:
        return flight_time(world, None, ordered[0].region)
    prev = ordered[k - 1]
    came = ordered[k - 2].region if k >= 2 else "start"
    where = after_task(world, prev.region) if prev.hold_end is not None else "entry"
    if where == "anywhere":
        return flight_time(world, prev.region, ordered[k].region)
    waits = any(b.offset > 0 or b.event is not None for b in prev.releases)
    return flight_time(
        world, prev.region, ordered[k].region, entered_from=came, drift=waits or where == "centre"
    )


def _latest_starts(ordered: tuple[Visit, ...]) -> list[float]:
    """When each leg starts at the latest: after the previous visit, entered at its deadline, ends,
    and after the leg's releases (∞ where a bound depends on an event not resolved this way)."""
    latest: dict[str, float] = {}
    out: list[float] = []
    end = 0.0
    for v in ordered:

        def at(b: At) -> float:
            return b.offset + (latest.get(b.event, math.inf) if b.event is not None else 0.0)

        out.append(max([end, *(at(b) for b in (*v.releases, *v.go))]))
        entry = at(v.deadline)
        latest[v.id] = entry
        end = (
            entry
            if v.hold_end is None
            else max(entry, at(v.hold_end) if v.hold_end.event != v.id else entry + v.hold_end.offset)
        )
    return out


def _precedences(d: Decomposition) -> tuple[dict[tuple[str, str], str], dict[str, list[At]]]:
    """The DAG's edges ``(u, v) -> why`` (v's visit comes after u's) and the release bounds they add.

    ``anchor``: v's window is anchored to u's event (nested ``◇_I (p ∧ ψ)``). ``precedence``
    (eq. 35): p is avoided until u's τ (+ hold), so every visit of p comes after u, released at
    the avoid window's end (eq. 35's ``◇_[τ, t_Jf] p₂``). Insertion-ordered; a repeated edge
    keeps its last reason.
    """
    edges: dict[tuple[str, str], str] = {}
    for v in d.visits:
        for b in (*v.releases, v.deadline, v.hold_end):
            if b is not None and b.event is not None and b.event != v.id:
                edges[(b.event, v.id)] = "anchor"
    released: dict[str, list[At]] = {}
    for a in d.avoids:
        if a.end.event is None:
            continue
        first = a.end.event
        for v in d.visits:
            if v.region == a.region and v.id != first:
                edges[(first, v.id)] = "precedence"
                released.setdefault(v.id, []).append(a.end)
    return edges, released


def _refuse_cycles(visits: tuple[Visit, ...], edges: Mapping[tuple[str, str], str]) -> dict[str, list[str]]:
    """The successor lists of the DAG; a cycle of precedences is a :class:`ScheduleError`."""
    by_id = {v.id: v for v in visits}
    succ: dict[str, list[str]] = {v.id: [] for v in visits}
    for u, w in edges:
        succ[u].append(w)
    cycle = _find_cycle(list(by_id), succ)
    if cycle:
        path = " → ".join(by_id[u].region for u in cycle) + f" → {by_id[cycle[0]].region}"
        raise ScheduleError(
            f"the precedences form a cycle ({path}): no order of the visits satisfies them all",
            span=by_id[cycle[0]].span,
        )
    return succ


def _search_order(
    visits: Mapping[str, Visit],
    index: Mapping[str, int],
    edges: Mapping[tuple[str, str], str],
    succ: Mapping[str, list[str]],
    topo: list[str],
    world: World | None,
    order: OrderSearch,
) -> tuple[OrderResult, OrderProblem]:
    """The visiting order (:mod:`mitlnav.plan.order`) with earliest-deadline-first as its first incumbent."""
    latest = _latest_guess(visits, topo)
    edd = tuple(_topological(list(visits), succ, lambda vid: (latest[vid], index[vid])))
    preds = {vid: frozenset(u for (u, w) in edges if w == vid) for vid in visits}
    problem = _problem(visits, index, preds, edd, _Travel(world))
    return order(problem), problem


def _leg_findings(
    problem: OrderProblem, visits: Mapping[str, Visit], order: tuple[str, ...], world: World | None
) -> list[str]:
    """The first leg of the order that no robot at the speed limit flies in time (with travel bounds).

    With the world's ``robot.max_speed`` it is a :class:`ScheduleError`; at the default speed, a
    warning. A visit late even with free travel is left to the timing check, which explains it.
    """
    state = _run(problem, order)
    if state.failure is None or world is None:
        return []
    i, available = state.failure
    positions = {vid: k for k, vid in enumerate(problem.ids)}
    free = _run(_problem(visits, positions, problem.predecessors, problem.edd, _Travel(None)), order)
    if free.failure is not None:
        return []
    ordered = [visits[vid] for vid in order]
    v = ordered[i]
    origin = ordered[i - 1].region if i > 0 else "start"
    lg = leg(world, origin, v.region)
    speed = speed_limit(world)
    if speed.explicit:
        raise ScheduleError(
            f"the leg {lg.describe(available)}: no robot at robot.max_speed = {speed.value:g} "
            f"can enter {v.region} by its deadline",
            span=v.span,
            hint="relax the deadline, raise robot.max_speed, or reorder the tasks",
        )
    return [
        f"the leg {lg.describe(available)}: faster than the default speed limit "
        f"{speed.value:g} (set robot.max_speed to make this an error); expect a violent manoeuvre"
    ]


def _renamed(
    ordered: tuple[Visit, ...],
    avoids: tuple[Avoid, ...],
    edges: Mapping[tuple[str, str], str],
    warnings: tuple[str, ...],
    merged: tuple[Merge, ...] = (),
    moved: tuple[tuple[str, At], ...] = (),
) -> Schedule:
    """The schedule with the events renamed τ1, τ2, … in visiting order, as the paper numbers them
    (a merged visit's event is the name of the visit that serves it)."""
    names = {v.id: f"tau{i + 1}" for i, v in enumerate(ordered)}
    alias = {m.dropped.id: m.kept for m in merged}
    for dropped in alias:
        kept = alias[dropped]
        while kept in alias:  # a visit kept by one merge may be dropped by a later one
            kept = alias[kept]
        names[dropped] = names[kept]

    def visit(v: Visit) -> Visit:
        return replace(
            v,
            id=names[v.id],
            releases=tuple(_rename(b, names) for b in v.releases),
            deadline=_rename(v.deadline, names),
            hold_end=None if v.hold_end is None else _rename(v.hold_end, names),
            go=tuple(_rename(b, names) for b in v.go),
        )

    renamed = tuple(visit(v) for v in ordered)
    avoids = tuple(replace(a, start=_rename(a.start, names), end=_rename(a.end, names)) for a in avoids)
    precedences = tuple((names[u], names[w], why) for (u, w), why in edges.items())
    served = tuple(replace(m, kept=names[m.kept], dropped=visit(m.dropped)) for m in merged)
    earlier = tuple((names[vid], _rename(b, names)) for vid, b in moved)
    return Schedule(renamed, avoids, precedences, _timing(renamed), warnings, served, earlier)


def _find_cycle(nodes: list[str], succ: Mapping[str, list[str]]) -> list[str]:
    """The nodes of one cycle of the graph, in order (empty when it is acyclic): depth-first search."""
    state: dict[str, int] = {}  # 1 on the current path, 2 finished
    for root in nodes:
        if root in state:
            continue
        path: list[str] = [root]
        state[root] = 1
        stack: list[tuple[str, int]] = [(root, 0)]
        while stack:
            u, i = stack[-1]
            if i < len(succ[u]):
                stack[-1] = (u, i + 1)
                w = succ[u][i]
                if state.get(w) == 1:
                    return path[path.index(w) :]
                if w not in state:
                    state[w] = 1
                    path.append(w)
                    stack.append((w, 0))
            else:
                state[u] = 2
                path.pop()
                stack.pop()
    return []


def _topological(
    nodes: list[str], succ: Mapping[str, list[str]], key: Callable[[str], tuple[float, int]]
) -> list[str]:
    """Topological order of a DAG, smallest ``key`` first among the ready nodes (Kahn's algorithm)."""
    indegree = {u: 0 for u in nodes}
    for u in nodes:
        for w in succ[u]:
            indegree[w] += 1
    ready = [(key(u), u) for u in nodes if indegree[u] == 0]
    heapq.heapify(ready)
    order: list[str] = []
    while ready:
        _, u = heapq.heappop(ready)
        order.append(u)
        for w in succ[u]:
            indegree[w] -= 1
            if indegree[w] == 0:
                heapq.heappush(ready, (key(w), w))
    return order


def _latest_guess(visits: Mapping[str, Visit], order: list[str]) -> dict[str, float]:
    """Latest entry of each visit with anchored deadlines resolved through their anchors' latest times."""
    out: dict[str, float] = {}
    for vid in order:
        dl = visits[vid].deadline
        out[vid] = dl.offset + (out.get(dl.event, 0.0) if dl.event and dl.event != vid else 0.0)
    return out


def _place_against_windows(
    visits: Mapping[str, Visit], avoids: tuple[Avoid, ...], latest: Mapping[str, float], world: World | None
) -> dict[str, Visit]:
    """Put each visit of p after or before every absolute window ``□_[a,b] ¬p`` it may overlap.

    After (a wait until b, then the reach) when the visit's latest entry is after b; otherwise
    before: the entry's deadline is tightened so that the visit ends, and the robot has left p,
    by a. A visit that fits neither is left as it is (the conflict check then explains).
    """
    out = dict(visits)
    for a in avoids:
        if a.start.event is not None or a.end.event is not None or a.end.is_infinite:
            continue
        for vid, v in list(out.items()):
            if v.region != a.region or v.hold_end is not None and v.hold_end.event is None:
                continue  # another region, or a stay (the conflict check judges stays)
            rel = max([b.offset for b in v.releases if b.event is None] + [0.0])
            if latest[vid] > a.end.offset:
                out[vid] = replace(v, go=(*v.go, a.end))  # wait until b, then go
                continue
            hold = v.hold_length or 0.0
            if v.deadline.event is not None or math.isinf(hold):
                continue
            cap = a.start.offset - hold - max(leave_time(world, v.region), _MIN_LEAVE)
            if rel < cap < v.deadline.offset:  # enter early enough to finish and leave by a
                out[vid] = replace(v, deadline=At(cap))
    return out


_MIN_LEAVE = 0.5
"""Least time the plan keeps for leaving a region before its avoid window opens (seconds)."""


class _Travel:
    """Least leg times between regions (and from the start), memoised; all zero without a world."""

    def __init__(self, world: World | None) -> None:
        self.world = world
        self.memo: dict[tuple[str, str], float] = {}

    def __call__(self, origin: str | None, goal: str) -> float:
        if self.world is None or origin == goal:
            return 0.0
        k = (origin or "start", goal)
        if k not in self.memo:
            self.memo[k] = leg(self.world, k[0], goal).time
        return self.memo[k]


@dataclass(frozen=True, slots=True)
class _Prefix:
    """A visiting-order prefix: event times so far, where the robot is, worst lateness, travel."""

    early: Mapping[str, float]
    late: Mapping[str, float]
    end_early: float
    region: str | None
    worst: float
    travel: float
    failure: tuple[int, float] | None  # (index, time available) of the first visit that cannot be met
    count: int


def _problem(
    visits: Mapping[str, Visit],
    index: Mapping[str, int],
    preds: Mapping[str, frozenset[str]],
    edd: tuple[str, ...],
    travel: _Travel,
) -> OrderProblem:
    """The order search's view of the visits: a prefix is timed with travel-time lower bounds."""
    ids = tuple(sorted(visits, key=lambda v: index[v]))

    def early(b: At, st: _Prefix | None) -> float:
        return b.offset + (st.early[b.event] if (b.event and st) else 0.0)

    def late(b: At, st: _Prefix | None) -> float:
        return b.offset + (st.late[b.event] if (b.event and st) else 0.0)

    def step(st: _Prefix | None, vid: str) -> _Prefix:
        v = visits[vid]
        here = st.region if st else None
        t_leg = travel(here, v.region)
        start = st.end_early if st else 0.0
        e = max([start + t_leg, *(early(b, st) for b in v.releases), *(early(b, st) + t_leg for b in v.go)])
        dl = late(v.deadline, st)
        lateness = e - dl if not (e == dl == 0.0) else -math.inf
        failure = st.failure if st else None
        if failure is None and lateness >= 0:
            failure = (st.count if st else 0, dl - start)
        early_map = {**(st.early if st else {}), vid: e}
        late_map = {**(st.late if st else {}), vid: dl}
        end = (
            e
            if v.hold_end is None
            else max(e, early(v.hold_end, _Prefix(early_map, late_map, 0, None, 0, 0, None, 0)))
        )
        return _Prefix(
            early_map,
            late_map,
            end,
            v.region,
            max(st.worst if st else -math.inf, lateness),
            (st.travel if st else 0.0) + t_leg,
            failure,
            (st.count if st else 0) + 1,
        )

    def score(st: _Prefix | None) -> tuple[float, float]:
        return (st.worst, st.travel) if st else (-math.inf, 0.0)

    def bound(st: _Prefix, remaining: frozenset[str]) -> float:
        worst = -math.inf
        for vid in remaining:
            v = visits[vid]
            if v.deadline.event is not None and v.deadline.event not in st.early:
                continue
            e = max(
                [
                    st.end_early + travel(st.region, v.region),
                    *(b.offset for b in v.releases if b.event is None),
                ]
            )
            worst = max(worst, e - late(v.deadline, st))
        return worst

    return OrderProblem(ids, preds, edd, step, score, bound)


def _run(p: OrderProblem, order: tuple[str, ...]) -> _Prefix:
    st: _Prefix | None = None
    for vid in order:
        st = p.step(st, vid)
    assert st is not None or not order
    return st if st is not None else _Prefix({}, {}, 0.0, None, -math.inf, 0.0, None, 0)


def _timing(visits: tuple[Visit, ...]) -> dict[str, Timing]:
    """Earliest/latest entry times in order; raises on contradictory deadlines (EDD test, docs/design.md §5).

    The latest times are the deadlines, then no later than the next visit's latest entry (less the
    hold between them: the next reach begins when this visit ends)."""
    timing: dict[str, Timing] = {}
    prev_end_early = 0.0

    def early(b: At) -> float:
        return b.offset + (timing[b.event].earliest if b.event else 0.0)

    def late(b: At) -> float:
        return b.offset + (timing[b.event].latest if b.event else 0.0)

    for v in visits:
        e = max([prev_end_early, *(early(b) for b in v.releases), *(early(b) for b in v.go)])
        dl = late(v.deadline)
        if e > dl or (e == dl and e > 0):
            before = f" the tasks scheduled before it end at t ≥ {number_text(prev_end_early)}"
            reason = f"{v.region} cannot be entered by its deadline t = {number_text(dl)} ({v.deadline}):" + (
                before if prev_end_early >= dl else f" its window opens only at t = {number_text(e)}"
            )
            raise ScheduleError(reason, span=v.span, hint="relax the deadline or reorder the tasks")
        timing[v.id] = Timing(e, dl)
        if v.hold_end is None:
            prev_end_early = e
            continue
        if v.hold_end.event is None and v.hold_end.offset <= e:
            raise ScheduleError(
                f"the stay in {v.region} must end at t = {v.hold_end}, before it can begin", span=v.span
            )
        prev_end_early = max(e, early(v.hold_end))
    # visits come one after the other: τ_k + h_k ≤ τ_{k+1} (a relative hold h_k), so no entry is later
    # than the next one's latest (less the hold between them)
    for v, nxt in zip(reversed(visits[:-1]), reversed(visits[1:]), strict=True):
        hold = v.hold_length if v.hold_length is not None and math.isfinite(v.hold_length) else 0.0
        t = timing[v.id]
        timing[v.id] = Timing(t.earliest, max(t.earliest, min(t.latest, timing[nxt.id].latest - hold)))
    return timing


def _check_avoid_conflicts(s: Schedule) -> None:
    """A region avoided while it must be occupied (after the waits and leaves placed) is a contradiction."""
    for a in s.avoids:
        for v in s.visits:
            if v.region != a.region:
                continue
            entry = At(0.0, v.id)
            end = s.end_of(v)
            if s.surely_before(a.end, entry) or s.surely_before(end, a.start):
                continue
            if math.isinf(a.end.offset) and a.start.offset == 0 and a.start.event is None:
                reason = f"{v.region} must be visited but is avoided at all times"
            else:
                reason = (
                    f"{v.region} is avoided on [{a.start}, {a.end}] but its visit "
                    f"(entry in [{_releases_text(v)}, {v.deadline}]) may fall in that window"
                )
            hint = f"the visit comes from the conjunct at {_where(v)}"
            if not math.isinf(a.end.offset):
                hint += f"; give it a window that lets it end before {a.start} or enter after {a.end}"
            raise ScheduleError(reason, span=a.span, hint=hint)


def _releases_text(v: Visit) -> str:
    return ", ".join(str(b) for b in v.releases) if len(v.releases) > 1 else str(v.releases[0])


def _where(v: Visit) -> str:
    return f"line {v.span.line}, column {v.span.column}" if v.span.line else "the spec"
