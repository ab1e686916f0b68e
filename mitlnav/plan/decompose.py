"""Decomposition of a normalised MITL conjunction into timed reach / hold / avoid tasks.

Responsibility: ``Formula → Decomposition`` using the paper's identities as *sufficient*
conditions (docs/paper.md §3): eq. (33) for reach-and-hold ``◇_I □_J q``, eq. (35) for
precedence ``¬p₂ U_I p₁`` and ``¬p₂ U_I □_J q`` (the nested form inside (37)), plus stays
``□_[a,b] p``, windowed avoids ``□_I ¬p`` and nested reaches ``◇_I (p ∧ ψ)`` whose windows are
anchored to the event time τ at which p is entered (Remark 4). A formula outside this fragment
raises :class:`~mitlnav.errors.UnsupportedFormula` pointing at the offending subformula.

Event names here are provisional (``v0``, ``v1``, … in order of appearance); the scheduler
renames them ``tau1``, ``tau2``, … in schedule order, as the paper numbers them.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from mitlnav.errors import ScheduleError, UnsupportedFormula, listing
from mitlnav.mitl.syntax import (
    NO_SPAN,
    Always,
    And,
    Const,
    Eventually,
    Formula,
    Implies,
    Interval,
    Not,
    Or,
    Prop,
    Span,
    Until,
)
from mitlnav.plan.bounds import ZERO, At, number_text

__all__ = ["Visit", "Avoid", "Patrol", "Decomposition", "decompose", "SetKind"]

SetKind = str  # "region" | "obstacle"


@dataclass(frozen=True, slots=True)
class Visit:
    """Reach ``region`` with entry time τ in ``[release, deadline]``, then hold/run its task until ``hold_end``.

    ``hold_end`` is ``None`` for a plain reach ``◇_I p``; ``At(h, id)`` for a hold of h seconds from
    the entry (eq. 33); an absolute ``At(b)`` for a stay ``□_[a,b] p``. ``releases`` holds every lower
    bound on the entry (the effective one is their maximum): the conjunct's own, and the ends of
    precedence windows added by the scheduler (eq. 35's ``◇_[τ, t_Jf] p₂``). ``go`` holds the ends
    of windows ``□_[a,b] ¬p`` of the visit's own region that the visit comes after: the robot waits
    (outside p) until then before it heads for p (set by the scheduler).
    """

    id: str
    region: str
    releases: tuple[At, ...]
    deadline: At
    hold_end: At | None
    rule: str
    span: Span = field(default=NO_SPAN, compare=False)
    go: tuple[At, ...] = ()

    @property
    def hold_length(self) -> float | None:
        """Length of a relative hold (``None`` for none or an absolute end)."""
        if self.hold_end is not None and self.hold_end.event == self.id:
            return self.hold_end.offset
        return None


@dataclass(frozen=True, slots=True)
class Avoid:
    """Stay out of ``region`` (a region or obstacle ball) on ``[start, end]`` (``□_I ¬p``)."""

    region: str
    start: At
    end: At
    rule: str
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True, slots=True)
class Patrol:
    """A bounded recurrence ``□_[a,b] ◇_[0,c] p`` (or ``◇_[0,c] □_[0,h] q``): ``region`` reached
    within ``period`` c of every t in [``start``, ``end``], each visit held ``hold`` seconds (0: none).
    ``brief``: the hold is not the formula's but the brief run of a task atom's task (the formula's
    horizon is then b + c, not b + c + h).

    The scheduler turns it into visits (:mod:`mitlnav.plan.patrol`: a timetable shared with the other
    patrols of the conjunction, from the travel times between them); ``id`` prefixes their ids.
    """

    id: str
    region: str
    start: At
    end: At
    period: float
    hold: float
    brief: bool = False
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True, slots=True)
class Decomposition:
    """The tasks of a formula: visits (reach / reach-hold / stay), avoids and patrols, in order of
    appearance. A region named more than once has a visit per conjunct; the scheduler merges those
    that one visit serves (:mod:`mitlnav.plan.merge`) and turns the patrols into visits."""

    visits: tuple[Visit, ...]
    avoids: tuple[Avoid, ...]
    patrols: tuple[Patrol, ...] = ()


HOLD_WINDOWS = ("exact", "paper")
MAX_PATROL_VISITS = 64


class _Builder:
    def __init__(
        self,
        kinds: Mapping[str, SetKind] | None,
        hold_window: str = "exact",
        tasked: frozenset[str] = frozenset(),
    ) -> None:
        if hold_window not in HOLD_WINDOWS:
            raise ValueError(f"hold_window must be one of {HOLD_WINDOWS}, got {hold_window!r}")
        self.kinds = kinds
        self.tasked = tasked
        self.hold_window = hold_window
        self.visits: list[Visit] = []
        self.avoids: list[Avoid] = []
        self.patrols: list[Patrol] = []

    # -- helpers -------------------------------------------------------------------------------
    def _new_id(self) -> str:
        return f"v{len(self.visits) + len(self.patrols)}"

    def _check_name(self, p: Prop) -> None:
        if self.kinds is not None and p.name not in self.kinds:
            raise UnsupportedFormula(
                f"unknown name {p.name!r}: the world has no region or obstacle of that name",
                span=p.span,
                hint=_suggest(p.name, self.kinds),
            )

    def _region(self, p: Prop, what: str) -> str:
        self._check_name(p)
        if self.kinds is not None and self.kinds[p.name] == "obstacle":
            raise UnsupportedFormula(f"{p.name} is an obstacle and cannot be {what}", span=p.span)
        return p.name

    @staticmethod
    def _base(anchor: str | None) -> At:
        return At(0.0, anchor) if anchor else ZERO

    # -- conjunct level ------------------------------------------------------------------------
    def conjunct(self, phi: Formula, anchor: str | None = None) -> None:
        match phi:
            case Const(True):
                return
            case Const(False):
                raise UnsupportedFormula("'false' can never hold", span=phi.span)
            case And(args):
                for a in args:
                    self.conjunct(a, anchor)
            case Always(itv, arg):
                self._always(phi, itv, arg, anchor)
            case Eventually(itv, arg):
                self._reach(phi, itv, arg, anchor, avoid=(), rule="◇")
            case Until(lhs, itv, rhs):
                avoid = self._avoid_sets(lhs)
                self._reach(phi, itv, rhs, anchor, avoid=avoid, rule="(35)")
            case Or(args) if any(isinstance(a, Const) for a in args):  # ⊤ ∨ φ ≡ ⊤, ⊥ ∨ φ ≡ φ
                if any(a == Const(True) for a in args):
                    return
                rest = tuple(a for a in args if not isinstance(a, Const))
                self.conjunct(rest[0] if len(rest) == 1 else Or(rest, span=phi.span), anchor)
            case Or():
                raise UnsupportedFormula(
                    "a disjunction cannot be planned: the controllers need one goal at a time (Section IV-D)",
                    span=phi.span,
                    hint="choose one of the alternatives, or plan each alternative as its own spec",
                )
            case Prop(name):
                raise UnsupportedFormula(
                    f"a bare proposition {name!r} only constrains t = 0",
                    span=phi.span,
                    hint=f"did you mean F[0, T] {name} (reach) or G[0, T] {name} (stay)?",
                )
            case Not(Prop(name)):
                raise UnsupportedFormula(
                    f"a bare '!{name}' only constrains t = 0", span=phi.span, hint=f"did you mean G !{name}?"
                )
            case Not(_):
                raise UnsupportedFormula(
                    "a negated temporal formula has no decomposition into reach/avoid tasks", span=phi.span
                )
            case Implies():
                raise UnsupportedFormula("an implication cannot be planned (normalise first)", span=phi.span)
            case _:
                raise UnsupportedFormula("unsupported formula", span=phi.span)

    def _always(self, phi: Formula, itv: Interval, arg: Formula, anchor: str | None) -> None:
        base = self._base(anchor)
        match arg:
            case Not(Prop() as p):
                self._check_name(p)
                self.avoids.append(
                    Avoid(
                        p.name,
                        _add(base, itv.lo, itv.lo_text),
                        _add(base, itv.hi, itv.hi_text),
                        "□¬",
                        phi.span,
                    )
                )
            case And(args):  # □_I (a ∧ b) ≡ □_I a ∧ □_I b
                for a in args:
                    self._always(phi, itv, a, anchor)
            case Const(True):
                return
            case Prop() as p:  # stay: reach p by a, then hold (or run its task) until b
                region = self._region(p, "a place to stay")
                vid = self._new_id()
                self.visits.append(
                    Visit(
                        vid,
                        region,
                        (base,),
                        _add(base, itv.lo, itv.lo_text),
                        _add(base, itv.hi, itv.hi_text),
                        "stay",
                        phi.span,
                    )
                )
            case Or() if _is_response(arg):
                raise UnsupportedFormula(
                    "a reactive (response) pattern G (p -> F ψ) cannot be planned: the plan is fixed "
                    "before the run, so it cannot react to where the robot happens to be",
                    span=phi.span,
                    hint="plan the response unconditionally (F[a, b] ψ), or a patrol G[a, b] F[0, c] p",
                )
            case Or():
                raise UnsupportedFormula(
                    "a disjunction under G cannot be planned (Section IV-D): a union of balls is not one goal",
                    span=arg.span,
                    hint="G (p | q) is implied by G p | G q, which can be planned: write that instead",
                )
            case Eventually(inner, body) if inner.lo == 0 and inner.bounded and _is_target(body):
                self._patrol(phi, itv, inner, body, anchor)
            case _:
                raise UnsupportedFormula(
                    "under G only a region (stay), a negated region or obstacle (avoid), "
                    "a patrol F[0, c] p or F[0, c] G[0, h] q, or a conjunction of those can be planned",
                    span=arg.span,
                )

    def _patrol(
        self, phi: Formula, itv: Interval, inner: Interval, body: Formula, anchor: str | None
    ) -> None:
        """Bounded recurrence ``□_[a,b] ◇_[0,c] p`` (or ``◇_[0,c] □_[0,h] q``, h < c): a :class:`Patrol`,
        which the scheduler turns into visits (a timetable, :mod:`mitlnav.plan.patrol`).

        A region with a task under G is a task atom (true where its task runs), so each visit of a
        patrol ``□ ◇_[0,c] p`` of such a region runs the task briefly, h = min(c/20, 0.25).
        """
        if not itv.bounded:
            raise UnsupportedFormula(
                "an unbounded patrol G F[0, c] p needs infinitely many visits",
                span=phi.span,
                hint="bound it, e.g. G[0, 60] F[0, c] p",
            )
        c = inner.hi
        h = 0.0
        brief = False
        if isinstance(body, Always):
            if body.interval.lo != 0 or not body.interval.bounded:
                raise UnsupportedFormula("a patrol's hold must be G[0, h] with h finite", span=body.span)
            h = body.interval.hi
            if not h < c:
                raise ScheduleError(
                    f"a patrol that holds for {number_text(h)} s at least every {number_text(c)} s "
                    "leaves no time to come back (needs h < c)",
                    span=phi.span,
                )
            region = self._region(body.arg, "patrolled")  # type: ignore[arg-type]
        else:
            assert isinstance(body, Prop)
            region = self._region(body, "patrolled")
            if region in self.tasked:
                # p stands under G, so it is a task atom (true where p's task runs, on a closed
                # interval): each visit runs the task briefly, h = min(c/20, 0.25)
                h = min(c / 20.0, 0.25)
                brief = True
        a, b = itv.lo, itv.hi
        n = max(1, math.ceil((b - a) / c - 1e-12))  # the fewest visits any trajectory needs
        if n > MAX_PATROL_VISITS:
            raise UnsupportedFormula(
                f"this patrol needs at least {n} visits (more than {MAX_PATROL_VISITS})",
                span=phi.span,
                hint="shorten G's window or lengthen F's",
            )
        base = self._base(anchor)
        self.patrols.append(
            Patrol(
                self._new_id(),
                region,
                _add(base, a, itv.lo_text),
                _add(base, b, itv.hi_text),
                c,
                h,
                brief,
                phi.span,
            )
        )

    def _avoid_sets(self, lhs: Formula) -> tuple[Prop, ...]:
        """The sets avoided on the left of a precedence Until (eq. 35): ``¬p₂``, ``¬p ∧ ¬q``, or ``⊤``."""
        match lhs:
            case Const(True):
                return ()
            case Not(Prop() as p):
                self._check_name(p)
                return (p,)
            case And(args):
                out: list[Prop] = []
                for a in args:
                    out.extend(self._avoid_sets(a))
                return tuple(out)
            case _:
                raise UnsupportedFormula(
                    "the left side of U must be a negated region or a conjunction of them "
                    "(precedence, eq. 35)",
                    span=lhs.span,
                )

    def _reach(
        self,
        phi: Formula,
        itv: Interval,
        body: Formula,
        anchor: str | None,
        *,
        avoid: tuple[Prop, ...],
        rule: str,
    ) -> None:
        if not itv.bounded:
            raise UnsupportedFormula(
                "a reach without a deadline cannot be planned by a prescribed-time controller",
                span=phi.span,
                hint="give the interval an upper bound, e.g. F[0, 20]",
            )
        base = self._base(anchor)
        match body:
            case Eventually(inner, arg) if not avoid:  # ◇_I ◇_J φ ≡ ◇_{I⊕J} φ
                if not inner.bounded:
                    raise UnsupportedFormula("a reach without a deadline cannot be planned", span=body.span)
                summed = Interval(
                    itv.lo + inner.lo,
                    itv.hi + inner.hi,
                    lo_text=_sum_text(itv.lo, itv.lo_text, inner.lo, inner.lo_text),
                    hi_text=_sum_text(itv.hi, itv.hi_text, inner.hi, inner.hi_text),
                )
                self._reach(phi, summed, arg, anchor, avoid=avoid, rule=rule)
                return
            case And(args):
                targets = [a for a in args if _is_target(a)]
                if len(targets) != 1:
                    raise UnsupportedFormula(
                        "the body of F/U must name exactly one region to reach "
                        f"(found {len(targets)}); reaching several regions at once is not supported",
                        span=body.span,
                    )
                vid = self._target(phi, itv, targets[0], base, avoid=avoid, rule=rule)
                rest = [a for a in args if a is not targets[0]]
                offset = _target_offset(targets[0])
                for a in rest:  # windows of the rest are anchored at the witness time τ − c
                    self._anchored(a, vid, offset)
                return
            case _ if _is_target(body):
                self._target(phi, itv, body, base, avoid=avoid, rule=rule)
                return
            case Or():
                raise UnsupportedFormula(
                    "a disjunction under F cannot be planned: the controllers need one goal (Section IV-D)",
                    span=body.span,
                    hint="choose one region, or write one spec per alternative",
                )
            case _:
                raise UnsupportedFormula(
                    "under F or on the right of U the planner needs a region p, G_J q (eq. 33), "
                    "or p ∧ ψ with ψ anchored at the entry time",
                    span=body.span,
                )

    def _anchored(self, phi: Formula, vid: str, offset: float) -> None:
        if offset == 0:
            self.conjunct(phi, vid)
            return
        raise UnsupportedFormula(
            "nested tasks after a hold whose window does not start at 0 are not supported", span=phi.span
        )

    def _target(
        self,
        phi: Formula,
        itv: Interval,
        target: Formula,
        base: At,
        *,
        avoid: tuple[Prop, ...],
        rule: str,
    ) -> str:
        vid = self._new_id()
        if isinstance(target, Prop):
            region = self._region(target, "reached")
            release = _add(base, itv.lo, itv.lo_text)
            deadline = _add(base, itv.hi, itv.hi_text)
            hold_end = None
            tag = rule
            avoid_end = At(0.0, vid)
        else:
            assert isinstance(target, Always) and isinstance(target.arg, Prop)
            hold = target.interval
            region = self._region(target.arg, "reached")
            # eq. (33): ◇_I □_J q ⇐ ◇_[lo+c, hi+c−|J|] p ∧ □_[τ, τ+|J|] q   (paper: τ_J = t_J − |I|)
            c, c_text = hold.lo, hold.lo_text
            release = _add(base, itv.lo + c, _sum_text(itv.lo, itv.lo_text, c, c_text))
            if hold.bounded:
                length_text = _diff_text(hold.hi, hold.hi_text, hold.lo, hold.lo_text)
                deadline = _add(base, itv.hi, itv.hi_text)
                if c:
                    deadline = deadline.shifted(c, c_text)
                if self.hold_window == "paper":  # the paper's (33): entry by t_J − |J|
                    deadline = deadline.shifted(hold.length, length_text, minus=True)
                hold_end = At(hold.length, vid, length_text)
            else:
                deadline = _add(base, itv.hi + c, _sum_text(itv.hi, itv.hi_text, c, c_text))
                hold_end = At(math.inf, vid)
            if deadline.offset <= release.offset:
                raise ScheduleError(
                    f"the hold of {number_text(hold.length)} s on {region} does not fit its window "
                    f"[{number_text(itv.lo)}, {number_text(itv.hi)}]: (33) as the paper writes it "
                    f"(planner.hold_window: paper) needs entry by {deadline.numeric()}, "
                    f"which is not after {release.numeric()}",
                    span=phi.span,
                    hint="lengthen the F/U window, shorten the G hold, or use planner.hold_window: exact",
                )
            tag = "(33)" if rule == "◇" else "(35)+(33)"
            avoid_end = hold_end if hold.bounded else At(0.0, vid)
        self.visits.append(Visit(vid, region, (release,), deadline, hold_end, tag, phi.span))
        for p in avoid:
            # eq. (35) and (37): □_[0, τ(+|J|)] ¬p₂ — kept through the task, as the paper's Fig. 4 does
            self.avoids.append(Avoid(p.name, base, avoid_end, "(35)", phi.span))
        return vid


def _is_response(phi: Or) -> bool:
    """``¬p ∨ ψ`` with ψ temporal: the normal form of ``p → ψ`` under G (a reactive response pattern)."""
    negs = [a for a in phi.args if isinstance(a, Not) and isinstance(a.arg, Prop)]
    temporal = [a for a in phi.args if isinstance(a, (Eventually, Always, Until))]
    return bool(negs) and bool(temporal)


def _is_target(phi: Formula) -> bool:
    return isinstance(phi, Prop) or (isinstance(phi, Always) and isinstance(phi.arg, Prop))


def _target_offset(phi: Formula) -> float:
    return phi.interval.lo if isinstance(phi, Always) else 0.0


def _add(base: At, value: float, text: str | None) -> At:
    if math.isinf(value):
        return At(math.inf, None)
    return base.shifted(value, text) if base.event or base.offset else At(value, None, text)


def _sum_text(a: float, at: str | None, b: float, bt: str | None) -> str | None:
    if at is None and bt is None:
        return None
    if b == 0 and bt is None:
        return at
    if a == 0 and at is None:
        return bt
    return f"{at or number_text(a)}+{bt or number_text(b)}"


def _diff_text(hi: float, ht: str | None, lo: float, lt: str | None) -> str | None:
    if lo == 0 and lt is None:
        return ht
    if ht is None and lt is None:
        return None
    return f"{ht or number_text(hi)}−{lt or number_text(lo)}"


def _suggest(name: str, kinds: Mapping[str, SetKind]) -> str | None:
    close = difflib.get_close_matches(name, list(kinds), n=3)
    if close:
        return "did you mean " + " or ".join(repr(c) for c in close) + "?"
    if kinds:
        return "known names: " + listing(sorted(kinds))
    return None


def decompose(
    phi: Formula,
    kinds: Mapping[str, SetKind] | None = None,
    *,
    hold_window: str = "exact",
    tasked: frozenset[str] = frozenset(),
) -> Decomposition:
    """Decompose a *normalised* formula into visits and avoids (eqs. 33, 35; Section IV-C).

    Parameters
    ----------
    phi : Formula
        The output of :func:`mitlnav.mitl.passes.normalize`.
    kinds : mapping name -> "region" | "obstacle", optional
        The world's sets. Without it every name is taken to be a region (compile without a world).
    hold_window : "exact" or "paper"
        The entry window of ``◇_[a,b] □_[0,h] q``: ``exact`` (default) enters by b, as the
        semantics needs; ``paper`` by b − h, as the paper's (33) writes it (Section V's t_e = 22).
    tasked : frozenset of str
        Regions that have a task: under G such a region is a task atom (true where its task runs),
        so each visit of a patrol ``□ ◇_[0,c] p`` of one runs the task briefly.

    Raises
    ------
    UnsupportedFormula
        For a subformula outside the fragment, with its span.
    ScheduleError
        For a hold longer than its window (t_a ≥ t_u in (37), with ``hold_window="paper"``).

    Examples
    --------
    >>> from mitlnav.mitl.syntax import Eventually, Interval, Prop
    >>> d = decompose(Eventually(Interval(0, 5), Prop("A")))
    >>> d.visits[0].region, str(d.visits[0].deadline)
    ('A', '5')
    """
    b = _Builder(kinds, hold_window, tasked)
    b.conjunct(phi)
    return Decomposition(tuple(b.visits), tuple(b.avoids), tuple(b.patrols))
