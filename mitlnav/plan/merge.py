"""Visits of one region that one visit serves: merged before they are scheduled.

Responsibility: ``visits, avoids → fewer visits, the same avoids renamed, and what was merged``.
A conjunction may name one region more than once (``F[0, 3.7] B ∧ … ∧ F[0, 32.5] B``). Planning
each conjunct as its own visit asks the robot to come back for something it has already done,
and the funnel of the looser visit aims at the looser deadline. Two rules, both *sufficient*
under the semantics of docs/semantics.md (closed balls, task atoms active on closed intervals,
windows anchored at events), each proved against the monitor in ``tests/test_merge.py``:

* **Implication.** A visit *requires* the region on [t, t + h] for some t in its window
  [l, u] (``◇_[l,u] □_[0,h] p``; h = 0 for a reach; a stay ``□_[a,b] p`` requires [a, b]). A
  visit *guarantees* the region on [τ, E(τ)] for its entry τ ∈ [r, d]: E = τ for a reach, τ + h
  for a hold (eq. 33), b for a stay. K implies D when every τ of K leaves a witness of D: with
  t = max(τ, l), ``d ≤ u`` and ``max(τ, l) + h_D ≤ E_K(τ)`` for every τ ∈ [r, d] — so
  ``◇_[0,a] p`` implies ``◇_[0,b] p`` for b ≥ a, a hold implies a shorter hold whose window
  contains it, and a stay implies every reach inside it. D is dropped. When something is
  anchored at D's event (a window of a nested ◇, the end of an eq. 35 avoid), the witness must be
  K's entry itself (τ ≥ l as well), so that D's event can be renamed K's.
* **Meet.** Two visits neither of which implies the other, whose windows overlap, and which no
  order can fly one after the other (the first one's hold ends after the second one's deadline
  whichever goes first): one visit entered in the intersection of the windows and held as long
  as the longer hold serves both.

Bounds are compared only on one clock (absolute time, or the same event τ); a window anchored at
the other visit's own event is read on that visit's clock. Open interval ends are not kept by the
decomposition (a visit's window is closed), so the rules do not see them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from mitlnav.plan.bounds import At, number_text

if TYPE_CHECKING:
    from mitlnav.plan.decompose import Avoid, Visit

__all__ = ["Merge", "merge_visits", "requirement", "guarantee", "implies", "meet"]

_SELF = "\0self"
"""The clock of the two visits being compared, once their events are identified."""


@dataclass(frozen=True, slots=True)
class Merge:
    """A visit ``dropped`` that the visit ``kept`` serves (``why``: ``"implied"`` or ``"meet"``)."""

    kept: str
    dropped: Visit
    why: str
    reason: str


@dataclass(frozen=True, slots=True)
class _Window:
    """A requirement or a guarantee on one clock: ``lo``/``hi`` the window, ``hold`` relative or
    ``end`` on the clock (``None`` when not set), ``math.inf`` for forever."""

    clock: str | None
    lo: float
    hi: float
    hold: float | None = None
    end: float | None = None


def requirement(v: Visit, anchor: str | None = None) -> _Window | None:
    """What the conjunct behind ``v`` needs: the region on [t, t + hold] for some t in [lo, hi], or
    on [hi, end] for a stay; bounds on ``anchor``'s event are read on the clock :data:`_SELF`.
    ``None`` when the bounds lie on more than one clock (not compared)."""

    def clock(b: At) -> str | None:
        return _SELF if anchor is not None and b.event == anchor else b.event

    c = clock(v.deadline)
    if c == v.id or any(clock(b) != c for b in v.releases):
        return None
    lo = max([b.offset for b in v.releases], default=-math.inf)
    if c is None:
        lo = max(lo, 0.0)  # time starts at 0
    hi = v.deadline.offset
    h = v.hold_end
    if h is None:
        return _Window(c, lo, hi, hold=0.0)
    if h.event == v.id:
        return _Window(c, lo, hi, hold=h.offset)
    if math.isinf(h.offset) or clock(h) == c:  # a stay □_[a,b] p: the region on [a, b], entered by a
        return _Window(c, hi, hi, end=h.offset)
    return None


def guarantee(v: Visit) -> _Window | None:
    """What flying ``v`` ensures: the region on [τ, τ + hold] (or up to ``end``) for its entry τ in
    [lo, hi] (``lo``: the largest release on the deadline's clock, −∞ when there is none)."""
    c = v.deadline.event
    if c == v.id:
        return None
    lo = max([b.offset for b in v.releases if b.event == c], default=-math.inf)
    if c is None:
        lo = max(lo, 0.0)
    hi = v.deadline.offset
    h = v.hold_end
    if h is None:
        return _Window(c, lo, hi, hold=0.0)
    if h.event == v.id:
        return _Window(c, lo, hi, hold=h.offset)
    if math.isinf(h.offset) or h.event == c:
        return _Window(c, lo, hi, end=h.offset)
    return None


def implies(keep: Visit, drop: Visit, *, witness_is_entry: bool = False) -> str | None:
    """Why flying ``keep`` meets ``drop``'s conjunct too (same region), or ``None`` when it may not.

    ``witness_is_entry``: ``drop``'s witness must be ``keep``'s entry itself (something is anchored at
    ``drop``'s event, which is then renamed ``keep``'s). ``keep`` must not be anchored at ``drop``.
    """
    if keep.region != drop.region or keep.id == drop.id:
        return None
    if any(b.event == drop.id for b in (*keep.releases, keep.deadline, keep.hold_end) if b is not None):
        return None
    g = guarantee(keep)
    r = requirement(drop, anchor=keep.id)
    if g is None or r is None:
        return None
    if r.clock == _SELF:  # drop's window is anchored at keep's entry τ: keep's guarantee from τ on
        if g.end is None:
            assert g.hold is not None
            left = g.hold
        else:
            left = g.end - g.hi  # the least that is left of a stay after its latest entry
        g = _Window(_SELF, 0.0, 0.0, hold=left)
    elif r.clock != g.clock:
        return None
    if not (g.hi <= r.hi and r.lo <= r.hi):
        return None
    if witness_is_entry and g.lo < r.lo:
        return None
    if not _covers(g, r):
        return None
    return _why(g, r)


def _covers(g: _Window, r: _Window) -> bool:
    """Whether every entry τ ∈ [g.lo, g.hi] keeps the region long enough for ``r``: ``E_g(τ) ≥ r.end``
    (a stay), else ``max(τ, r.lo) + r.hold ≤ E_g(τ)`` (the witness max(τ, r.lo), inside the hold)."""
    if r.end is not None:
        if g.end is not None:
            return g.end >= r.end
        assert g.hold is not None
        return g.lo > -math.inf and g.lo + g.hold >= r.end
    assert r.hold is not None
    if g.end is not None:
        return max(g.hi, r.lo) + r.hold <= g.end
    assert g.hold is not None
    ok = g.hi < r.lo or r.hold <= g.hold  # entries at or after r.lo: the witness is the entry
    if g.lo < r.lo:  # entries before r.lo: the witness is r.lo, which the hold must reach
        ok = ok and g.lo > -math.inf and r.lo + r.hold <= g.lo + g.hold
    return ok


def _num(x: float) -> str:
    return number_text(x)


def _where(v: Visit) -> str:
    return f"line {v.span.line}, column {v.span.column}" if v.span.line else f"visit {v.id}"


def _text(w: _Window) -> str:
    held = ""
    if w.end is not None:
        held = f", held until {_num(w.end)}"
    elif w.hold:
        held = f", held {_num(w.hold)} s"
    return f"[{_num(w.lo)}, {_num(w.hi)}]{held}"


def _why(g: _Window, r: _Window) -> str:
    if r.clock == _SELF:
        return f"its window [τ+{_num(max(r.lo, 0.0))}, τ+{_num(r.hi)}] is anchored at this entry τ, and this visit covers it"
    if r.end is not None:
        return f"an entry in {_text(g)} keeps the region over [{_num(r.hi)}, {_num(r.end)}]"
    return f"an entry in {_text(g)} meets {_text(r)}"


def meet(a: Visit, b: Visit, *, needed: bool = True) -> Visit | None:
    """One visit that serves both ``a`` and ``b`` when no order of two visits can (see the module),
    or, with ``needed=False``, whenever one can (two visits the order puts next to each other).

    Returns ``a`` with the intersection of the two entry windows and a hold that covers both, or
    ``None`` when the two can be flown one after the other (``needed``), their windows do not
    overlap, they are not on one clock, or either waits out an avoid window of its region (``go``).
    """
    if a.go or b.go:
        return None
    if a.region != b.region:
        return None
    ga, gb, ra, rb = guarantee(a), guarantee(b), requirement(a), requirement(b)
    if ga is None or gb is None or ra is None or rb is None:
        return None
    if not (ga.clock == gb.clock == ra.clock == rb.clock) or ga.lo == -math.inf or gb.lo == -math.inf:
        return None
    if needed and (_sequential(ga, gb) or _sequential(gb, ga)):
        return None
    lo, hi = max(ga.lo, gb.lo), min(ga.hi, gb.hi)
    if not lo < hi:
        return None
    clock = ga.clock
    release = max((x for x in (*a.releases, *b.releases) if x.event == clock), key=lambda x: x.offset)
    deadline = a.deadline if a.deadline.offset <= b.deadline.offset else b.deadline
    relative = [v.hold_end for v in (a, b) if v.hold_end is not None and v.hold_end.event == v.id]
    longest = max(relative, key=lambda x: x.offset, default=None)
    ends = [w.end for w in (ga, gb) if w.end is not None]
    hold_end: At | None
    if not ends:
        hold_end = None if longest is None else At(longest.offset, a.id, longest.text)
    else:  # a stay among them: held to the latest end, or longer when a relative hold needs it
        end = max([*ends, hi + (longest.offset if longest is not None else 0.0)])
        hold_end = At(end, clock)
    out = replace(a, releases=(release,), deadline=deadline, hold_end=hold_end, rule=f"{a.rule}∧{b.rule}")
    g = guarantee(out)
    if g is None or not all(g.hi <= r.hi and _covers(g, r) for r in (ra, rb)):
        return None
    return out


def _sequential(first: _Window, second: _Window) -> bool:
    """Whether ``second`` can be entered by its deadline after ``first``'s hold, flown first, ends."""
    if first.end is not None:
        end = first.end
    else:
        assert first.hold is not None
        end = first.lo + first.hold
    return max(end, second.lo) < second.hi


def merge_visits(
    visits: tuple[Visit, ...], avoids: tuple[Avoid, ...]
) -> tuple[tuple[Visit, ...], tuple[Avoid, ...], tuple[Merge, ...]]:
    """Drop the visits another visit of their region implies, then meet the pairs that need it.

    Each dropped visit's event is renamed the kept one's in every bound (other visits' windows,
    avoid windows). The kept visit keeps its place in the order of appearance. Repeated until
    nothing changes (a meet may imply a third visit).
    """
    merges: list[Merge] = []
    current = list(visits)
    current_avoids = list(avoids)
    changed = True
    while changed:
        changed = False
        for i, d in enumerate(current):
            anchored = _is_anchor(d.id, current, current_avoids)
            for k in current:
                if k is d:
                    continue
                why = implies(k, d, witness_is_entry=anchored)
                if why is None or (implies(d, k) is not None and current.index(k) > i):
                    continue  # mutual implication: the first of the two stays
                merges.append(Merge(k.id, d, "implied", why))
                current, current_avoids = _drop(current, current_avoids, d.id, k.id)
                changed = True
                break
            if changed:
                break
        if changed:
            continue
        for i, a in enumerate(current):
            for b in current[i + 1 :]:
                m = meet(a, b)
                if m is None:
                    continue
                g = guarantee(m)
                assert g is not None
                why = (
                    f"no order of two visits meets both windows, so one entry in {_text(g)} serves this "
                    f"conjunct and the one at {_where(a)}"
                )
                merges.append(Merge(a.id, b, "meet", why))
                current = [m if v is a else v for v in current]
                current, current_avoids = _drop(current, current_avoids, b.id, a.id)
                changed = True
                break
            if changed:
                break
    return tuple(current), tuple(current_avoids), tuple(merges)


def _is_anchor(vid: str, visits: list[Visit], avoids: list[Avoid]) -> bool:
    """Whether a bound of another visit or of an avoid window refers to event ``vid``."""
    for v in visits:
        if v.id != vid and any(
            b.event == vid for b in (*v.releases, v.deadline, v.hold_end) if b is not None
        ):
            return True
    return any(a.start.event == vid or a.end.event == vid for a in avoids)


def _drop(
    visits: list[Visit], avoids: list[Avoid], dropped: str, kept: str
) -> tuple[list[Visit], list[Avoid]]:
    def ren(b: At) -> At:
        return At(b.offset, kept, b.text) if b.event == dropped else b

    out: list[Visit] = []
    for v in visits:
        if v.id == dropped:
            continue
        out.append(
            replace(
                v,
                releases=tuple(dict.fromkeys(ren(b) for b in v.releases)),
                deadline=ren(v.deadline),
                hold_end=None if v.hold_end is None else ren(v.hold_end),
            )
        )
    return out, [replace(a, start=ren(a.start), end=ren(a.end)) for a in avoids]
