"""Scheduling of the decomposed tasks: precedence DAG, earliest-deadline order, event-anchored windows.

Responsibility: ``Decomposition → Schedule``. Builds a DAG of visits whose edges are the
precedences the formula implies (a window anchored to another visit's τ; a region avoided until
another visit's τ, eq. 35), orders it topologically with earliest-deadline-first tie-breaking
(Jackson's rule, exact for unbounded inputs and zero release times, docs/design.md §5), renames
the events τ1, τ2, … in that order, and checks consistency: cycles, a hold longer than its
window, deadlines that contradict each other, an avoided region that must be visited.
Travel is assumed to take arbitrarily little time (the PPC of eq. 15 can be made as fast as
needed), so the checks are necessary conditions on the timing, not on the geometry.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING

from mitlnav.errors import ScheduleError
from mitlnav.frozen import FrozenDict
from mitlnav.plan.bounds import At, number_text
from mitlnav.plan.decompose import Avoid, Decomposition, Visit

if TYPE_CHECKING:  # networkx loads only when ``Schedule.dag`` is asked for
    import networkx as nx

__all__ = ["Schedule", "schedule", "Timing"]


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

    Derived on construction (read-only, not compared): ``positions`` (event -> index in ``visits``),
    ``origin_separations`` (:meth:`separation` from time 0), ``permanent_avoids`` (regions avoided on [0, ∞), in every mode) and
    ``windowed_avoids`` (the others).
    """

    visits: tuple[Visit, ...]
    avoids: tuple[Avoid, ...]
    precedences: tuple[tuple[str, str, str], ...]
    timing: Mapping[str, Timing]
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
    def dag(self) -> nx.DiGraph:
        """The precedence DAG as a frozen ``networkx.DiGraph`` (nodes: event names with attribute ``visit``).

        Built on first access only (so that planning does not load networkx); copy it to change it.
        """
        import networkx as nx

        g: nx.DiGraph = nx.DiGraph()
        for i, v in enumerate(self.visits):
            g.add_node(v.id, visit=v, index=i)
        for u, v2, why in self.precedences:
            g.add_edge(u, v2, why=why)
        return nx.freeze(g)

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
        return self._forward(first, i + 1, j + 1).get(second, -math.inf)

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
        """Bounds that the entry time ``event`` is never below: its releases and the previous visit's end."""
        return self._lower_bounds_at(self.positions[event])

    def _lower_bounds_at(self, i: int) -> tuple[At, ...]:
        v = self.visits[i]
        prev = (self.end_of(self.visits[i - 1]),) if i > 0 else ()
        return tuple(v.releases) + prev


def _rename(b: At, names: Mapping[str, str]) -> At:
    return b if b.event is None else At(b.offset, names[b.event], b.text)


def schedule(d: Decomposition) -> Schedule:
    """Order the visits and anchor their windows (Section IV-D; docs/design.md §5).

    Raises
    ------
    ScheduleError
        On a cycle of precedences, contradictory deadlines, or a region both visited and avoided
        at the same time; the error points at the conjunct concerned.
    """
    visits = {v.id: v for v in d.visits}
    index = {v.id: i for i, v in enumerate(d.visits)}
    edges: dict[tuple[str, str], str] = {}  # insertion-ordered; a repeated edge keeps its last reason
    # precedence 1: a window anchored to another visit's event (nested ◇_I (p ∧ ψ))
    for v in d.visits:
        for b in (*v.releases, v.deadline, v.hold_end):
            if b is not None and b.event is not None and b.event != v.id:
                edges[(b.event, v.id)] = "anchor"
    # precedence 2 (eq. 35): p avoided until another visit's τ (+hold) ⇒ every visit of p comes after
    extra_release: dict[str, list[At]] = {}
    for a in d.avoids:
        if a.end.event is None:
            continue
        first = a.end.event
        for v in d.visits:
            if v.region == a.region and v.id != first:
                edges[(first, v.id)] = "precedence"
                extra_release.setdefault(v.id, []).append(a.end)
    succ: dict[str, list[str]] = {vid: [] for vid in visits}
    for u, w in edges:
        succ[u].append(w)
    cycle = _find_cycle(list(visits), succ)
    if cycle:
        names = " → ".join(visits[u].region for u in cycle) + f" → {visits[cycle[0]].region}"
        first = visits[cycle[0]]
        raise ScheduleError(
            f"the precedences form a cycle ({names}): no order of the visits satisfies them all",
            span=first.span,
        )
    visits = {
        k: (replace(v, releases=v.releases + tuple(extra_release[k])) if k in extra_release else v)
        for k, v in visits.items()
    }
    latest_guess = _latest_guess(visits, _topological(list(visits), succ, lambda vid: (0.0, index[vid])))

    def key(vid: str) -> tuple[float, int]:
        return (latest_guess[vid], index[vid])

    order = _topological(list(visits), succ, key)
    names = {vid: f"tau{i + 1}" for i, vid in enumerate(order)}
    renamed: list[Visit] = []
    for vid in order:
        v = visits[vid]
        renamed.append(
            replace(
                v,
                id=names[vid],
                releases=tuple(_rename(b, names) for b in v.releases),
                deadline=_rename(v.deadline, names),
                hold_end=None if v.hold_end is None else _rename(v.hold_end, names),
            )
        )
    avoids = tuple(replace(a, start=_rename(a.start, names), end=_rename(a.end, names)) for a in d.avoids)
    precedences = tuple((names[u], names[w], why) for (u, w), why in edges.items())
    timing = _timing(renamed)
    s = Schedule(tuple(renamed), avoids, precedences, timing)
    _check_avoid_conflicts(s)
    return s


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


def _timing(visits: tuple[Visit, ...]) -> dict[str, Timing]:
    """Earliest/latest entry times in order; raises on contradictory deadlines (EDD test, §5.2)."""
    timing: dict[str, Timing] = {}
    prev_end_early = 0.0

    def early(b: At) -> float:
        return b.offset + (timing[b.event].earliest if b.event else 0.0)

    def late(b: At) -> float:
        return b.offset + (timing[b.event].latest if b.event else 0.0)

    for v in visits:
        e = max([prev_end_early, *(early(b) for b in v.releases)])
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
    return timing


def _check_avoid_conflicts(s: Schedule) -> None:
    """A region avoided while it must be occupied is a contradiction (or needs a wait mode: unsupported)."""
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
                hint += (
                    f"; give it a window that opens after {a.end} or closes before {a.start} "
                    "(the planner has no wait mode to sit out an avoid window)"
                )
            raise ScheduleError(reason, span=a.span, hint=hint)


def _releases_text(v: Visit) -> str:
    return ", ".join(str(b) for b in v.releases) if len(v.releases) > 1 else str(v.releases[0])


def _where(v: Visit) -> str:
    return f"line {v.span.line}, column {v.span.column}" if v.span.line else "the spec"
