"""Order search over the visits of a schedule: branch and bound over precedence-respecting orders.

Responsibility: ``OrderProblem → OrderResult``, the visiting order that minimises the worst
lateness (entry's earliest time minus its deadline) and then the total travel time, with the
travel-time lower bounds of :mod:`mitlnav.plan.travel` in the bounds. Earliest-deadline-first
(Jackson's rule) is the first incumbent; a problem too large for the node budget returns the best
order found with a note saying the search was heuristic. The scheduler passes the search in
(:func:`mitlnav.plan.schedule.schedule`'s ``order``), so another strategy can replace it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["OrderProblem", "OrderResult", "OrderSearch", "branch_and_bound", "earliest_deadline_first"]

NODE_BUDGET = 20_000
EXACT_LIMIT = 12
"""More visits than this: the EDD order is kept when it meets every deadline (a heuristic, said so)."""


@dataclass(frozen=True)
class OrderProblem:
    """What an order search needs, independent of how visits are timed.

    ``step(state, id)`` extends a prefix (``state=None``: the empty prefix) and returns the new
    state; ``score(state)`` is the pair (worst lateness, travel) to minimise; ``bound(state,
    remaining)`` a lower bound on the worst lateness of any completion. ``edd`` is the
    earliest-deadline-first order, the first incumbent.
    """

    ids: tuple[str, ...]
    predecessors: Mapping[str, frozenset[str]]
    edd: tuple[str, ...]
    step: Callable[[Any, str], Any]
    score: Callable[[Any], tuple[float, float]]
    bound: Callable[[Any, frozenset[str]], float]


@dataclass(frozen=True, slots=True)
class OrderResult:
    """The order found, whether it is proven best (``exact``), and a note for the report."""

    order: tuple[str, ...]
    exact: bool
    note: str = ""
    nodes: int = 0


OrderSearch = Callable[[OrderProblem], OrderResult]


def _run(p: OrderProblem, order: tuple[str, ...]) -> Any:
    state = None
    for vid in order:
        state = p.step(state, vid)
    return state


def earliest_deadline_first(p: OrderProblem) -> OrderResult:
    """Jackson's rule on the precedence DAG (exact only without release times and travel)."""
    return OrderResult(p.edd, False, "earliest-deadline-first order (no search)")


def branch_and_bound(
    p: OrderProblem, *, budget: int = NODE_BUDGET, exact_limit: int = EXACT_LIMIT
) -> OrderResult:
    """Depth-first branch and bound over the orders that respect ``predecessors``.

    The incumbent starts as the EDD order. A prefix is pruned when its lower bound on the worst
    lateness is no better than the incumbent's (and equal travel cannot win). Stops after
    ``budget`` prefixes with the best order found so far (``exact=False``). With more than
    ``exact_limit`` visits an EDD order that meets every deadline is kept as it is (heuristic).
    """
    if not p.ids:
        return OrderResult((), True, "", 0)
    best_order = p.edd
    best = p.score(_run(p, p.edd))
    if len(p.ids) > exact_limit and best[0] < 0:
        note = (
            f"the visiting order is earliest-deadline-first, which meets every deadline: {len(p.ids)} visits "
            f"are too many for the exact order search (at most {exact_limit}), so it is not proven best"
        )
        return OrderResult(best_order, False, note, 0)
    nodes = 0
    exhausted = False
    stack: list[tuple[tuple[str, ...], Any]] = [((), None)]
    all_ids = frozenset(p.ids)
    while stack:
        prefix, state = stack.pop()
        nodes += 1
        if nodes > budget:
            exhausted = True
            break
        placed = frozenset(prefix)
        remaining = all_ids - placed
        if not remaining:
            s = p.score(state)
            if s < best:
                best, best_order = s, prefix
            continue
        if state is not None:
            lb = max(p.score(state)[0], p.bound(state, remaining))
            if lb > best[0] or (lb == best[0] and p.score(state)[1] >= best[1]):
                continue
        ready = [v for v in p.ids if v in remaining and p.predecessors[v] <= placed]
        children = [(v, p.step(state, v)) for v in ready]
        children.sort(key=lambda c: p.score(c[1]), reverse=True)  # best child popped first
        for v, st in children:
            stack.append(((*prefix, v), st))
    if exhausted:
        note = (
            f"the visiting order is the best of {budget} partial orders searched, not proven best "
            f"({len(p.ids)} visits are too many for the exact search)"
        )
        return OrderResult(best_order, False, note, nodes)
    return OrderResult(best_order, True, "", nodes)
