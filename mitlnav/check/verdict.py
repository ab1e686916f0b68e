"""The verdict of a trajectory against the *original* formula: per conjunct, three-valued, explained.

Responsibility: split the original formula at its top-level ``∧``, add one ``G ¬O`` per world obstacle
the spec does not name (obstacles are always checked, docs/semantics.md §1), evaluate each conjunct exactly with
:mod:`mitlnav.check.monitor` (Boolean on interval sets, robustness on PL signals, pessimistic / optimistic
completion of the unknown future), and explain each result in one line. Input: formula, trajectory,
world; output: :class:`Verdict` (frozen), with :meth:`Verdict.to_json` and :meth:`Verdict.render`.

Status of a conjunct: ``satisfied`` / ``violated`` when both completions of the future after T agree;
``holds on [t0, T]`` when they do not, the finite-trace semantics holds and what is left open is only an
unbounded safety obligation (docs/semantics.md §7: unbounded G is reported as holding on [0, T]; counted as
satisfied); ``undecided`` otherwise (the trace is shorter than the conjunct's horizon).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, assert_never

import numpy as np

from mitlnav.check.atoms import (
    TASK_SUFFIX,
    Interpolation,
    Refined,
    atom_balls,
    atom_signals_of,
    base_name,
    coarse_sampling,
    refine,
    tag_task_atoms,
)
from mitlnav.check.monitor import Completion, Evaluation, evaluate, satisfaction
from mitlnav.check.signals import IntervalSet, Signal
from mitlnav.errors import Source as _Source
from mitlnav.errors import SpecError, TrajectoryError
from mitlnav.mitl.passes import atoms as atom_names
from mitlnav.mitl.passes import conjuncts, horizon
from mitlnav.mitl.printer import interval_text, number_text, to_text
from mitlnav.mitl.syntax import (
    UNBOUNDED,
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
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import Ball, World

__all__ = ["Clock", "ConjunctVerdict", "Verdict", "check"]

SATISFIED, VIOLATED, UNDECIDED = "satisfied", "violated", "undecided"


@dataclass(frozen=True, slots=True)
class Clock:
    """How a report shows times: relative to the log's first sample ``t0``, and, when the log's clock is
    not 0 there, with the absolute stamp beside them (docs/logs.md).

    ``origin`` is the absolute time of the trajectory's ``t = 0`` (:attr:`Trajectory.origin`), so a time
    ``t`` of the trajectory is ``t - t0`` seconds into the log and stamp ``origin + t``.
    """

    t0: float = 0.0
    origin: float = 0.0

    @property
    def stamped(self) -> bool:
        """Whether the log's first stamp is not 0 (absolute stamps are then shown beside the times)."""
        return self.t0 + self.origin != 0.0

    def rel(self, t: float) -> str:
        """``t`` relative to the first sample, as the reports print it (two decimals)."""
        return f"{t - self.t0:.2f}"

    def stamp(self, t: float) -> str:
        """The absolute stamp of ``t``."""
        return f"{self.origin + t:.2f}"

    def at(self, t: float) -> str:
        """``3.98 s``, or ``3.98 s (stamp 1734567893.98 s)`` on a stamped log."""
        return f"{self.rel(t)} s" + (f" (stamp {self.stamp(t)} s)" if self.stamped else "")


@dataclass(frozen=True)
class ConjunctVerdict:
    """The verdict of one top-level conjunct.

    Attributes
    ----------
    text : str
        The conjunct as printed by :func:`mitlnav.mitl.printer.to_text` (plus ``(world obstacle)``).
    span : Span
        Where it is in the spec (``NO_SPAN`` for a world obstacle).
    status : str
        ``"satisfied"``, ``"violated"``, ``"undecided"`` or ``"holds on [t0, T]"``.
    satisfied : bool or None
        None when undecided.
    robustness : float
        Finite-trace robustness at t0; ``robustness_bounds`` are the pessimistic / optimistic values.
    first_failure : float or None
        For ``G``: the first time the body fails in the window; for ``F``: the deadline that passed;
        for ``U``: the earlier of the time the left side fails and the deadline. None if it did not fail.
    witness : float or None
        For ``F`` and ``U``: the first time the goal holds (with the left side held until then).
    """

    text: str
    span: Span
    status: str
    satisfied: bool | None
    robustness: float
    robustness_bounds: tuple[float, float]
    horizon: float
    first_failure: float | None
    witness: float | None
    explanation: str
    origin: str = "spec"

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "text": self.text,
            "satisfied": self.satisfied,
            "status": self.status,
            "robustness": _num(self.robustness),
            "robustness_bounds": [_num(self.robustness_bounds[0]), _num(self.robustness_bounds[1])],
            "horizon": _num(self.horizon),
            "first_failure": self.first_failure,
            "witness": self.witness,
            "explanation": self.explanation,
            "origin": self.origin,
        }
        if self.span.line:
            out["line"] = self.span.line
            out["column"] = self.span.column
        return out


@dataclass(frozen=True)
class Verdict:
    """The verdict of a trajectory: overall (``satisfied`` is None when undecided) and per conjunct.

    ``horizon`` is ``hrz(φ)`` (docs/semantics.md §5; ``inf`` with an unbounded ``G``); ``decision_horizon`` the
    trace length after which only unbounded safety obligations remain open (they are checked on [t0, T]).

    Robustness convention (one, for every verdict, decided or not): ``robustness`` is the finite-trace
    robustness of the whole formula at t0, the minimum of the conjuncts' ``robustness`` (windows
    truncated to the trace: what the trace shows so far); ``robustness_bounds`` is ``(low, high)``, the
    minimum of the conjuncts' pessimistic and optimistic values: the robustness of every continuation of
    the trace after T lies between them. When the verdict is decided by the horizon, all three agree.
    """

    satisfied: bool | None
    robustness: float
    horizon: float
    decision_horizon: float
    start: float
    duration: float
    conjuncts: tuple[ConjunctVerdict, ...]
    interpolation: str = "geometric"
    notes: tuple[str, ...] = ()
    robustness_bounds: tuple[float, float] = (math.nan, math.nan)
    origin: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict: ``satisfied``, ``robustness`` (at t0), ``horizon``, ``decision_horizon``, ``conjuncts``.

        Non-finite numbers become the strings ``"inf"`` / ``"-inf"``.
        """
        return {
            "satisfied": self.satisfied,
            "status": _overall(self.satisfied),
            "robustness": _num(self.robustness),
            "robustness_bounds": [_num(self.robustness_bounds[0]), _num(self.robustness_bounds[1])],
            "horizon": _num(self.horizon),
            "decision_horizon": _num(self.decision_horizon),
            "start": self.start,
            "duration": self.duration,
            "first_stamp": self.origin + self.start,
            "interpolation": self.interpolation,
            "notes": list(self.notes),
            "conjuncts": [c.to_json() for c in self.conjuncts],
        }

    def render(self) -> str:
        """A terminal report: one headline, then one line per conjunct with its explanation."""
        low, high = self.robustness_bounds
        bounds = ""
        if self.satisfied is None and not (math.isnan(low) or math.isnan(high)):
            bounds = f" on the trace (any continuation: between {_fmt(low)} and {_fmt(high)})"
        clock = Clock(self.start, self.origin)
        stamp = f", from the first stamp {clock.stamp(self.start)} s" if clock.stamped else ""
        head = (
            f"verdict: {_overall(self.satisfied).upper()}  robustness {_fmt(self.robustness)}{bounds} at t = "
            f"{clock.rel(self.start)}  (horizon {_horizon_text(self)}, trace [{clock.rel(self.start)}, "
            f"{clock.rel(self.duration)}] s{stamp})"
        )
        lines = [head]
        mark = {True: "ok  ", False: "FAIL", None: "??  "}
        for c in self.conjuncts:
            where = f"line {c.span.line}: " if c.span.line else ""
            lines.append(f"  {mark[c.satisfied]} {where}{c.text}")
            lines.append(f"         {c.status}, robustness {_fmt(c.robustness)}: {c.explanation}")
        return "\n".join(lines)


def _horizon_text(v: Verdict) -> str:
    if v.horizon == v.decision_horizon:
        return f"{_fmt(v.horizon)} s"
    return f"{_fmt(v.decision_horizon)} s + unbounded G checked on the trace"


def _overall(s: bool | None) -> str:
    return SATISFIED if s is True else (VIOLATED if s is False else UNDECIDED)


def _num(v: float) -> float | str:
    return float(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")


def _fmt(v: float) -> str:
    return f"{v:.4g}" if math.isfinite(v) else ("inf" if v > 0 else "-inf")


def _t(v: float) -> str:
    return f"{v:.2f}"


def _short_of(t0: float, end: float, hrz: float) -> str:
    """The trace ends at T, before the horizon: with as many digits as it takes to see the gap (times
    relative to the first sample)."""
    length = end - t0
    shown_end, shown_reach = _t(length), _fmt(hrz)
    if math.isfinite(hrz) and float(shown_end) >= float(shown_reach):  # rounding hides the gap
        shown_end, shown_reach = repr(length), repr(hrz)
    return f"the trace ends at T = {shown_end} s, before the horizon {shown_reach} s"


def check(
    phi: Formula,
    traj: Trajectory,
    world: World,
    *,
    source_text: str | None = None,
    interpolation: Interpolation = "geometric",
) -> Verdict:
    """Check ``traj`` against the original formula ``phi`` in ``world`` (exact dense-time semantics).

    Parameters
    ----------
    phi : Formula
        The formula as parsed (not normalised); its top-level ``∧`` gives the conjuncts.
    traj : Trajectory
        Samples on ``[t0, T]``; the verdict is at ``t0``.
    world : World
        Regions (with tasks) and obstacles; every obstacle is checked, named in ``phi`` or not.
    source_text : str, optional
        The spec's text, so that errors can show the line and a caret.
    interpolation : {"geometric", "robustness"}
        Between samples the robot moves in a straight line (``"geometric"``: crossings and closest
        approaches inserted, :func:`mitlnav.check.atoms.refine`), or each atom's robustness is linear
        in time (``"robustness"``, the Breach / rtamt convention).

    Raises
    ------
    SpecError
        An atom that the world does not define (with its span).
    """
    try:
        return _check(phi, traj, world, interpolation)
    except SpecError as e:
        if source_text is not None and e.source is None:
            raise e.with_source(_Source(source_text, world.spec_name)) from None
        raise


#: One top-level conjunct: the formula as written, its task-tagged form, and where it comes from.
Part = tuple[Formula, Formula, str]

#: An explanation: (first failure, witness, one line of text).
Explained = tuple[float | None, float | None, str]


def conjunct_parts(phi: Formula, world: World) -> list[Part]:
    """The conjuncts that are checked: ``phi``'s top-level ``∧``, then ``G ¬O`` for every world obstacle
    the spec does not name; each with its task (Q) occurrences tagged."""
    named = atom_names(phi)
    extra = [o for o in world.obstacles if o not in named]
    parts: list[tuple[Formula, str]] = [(c, "spec") for c in conjuncts(phi)]
    parts += [(Always(UNBOUNDED, Not(Prop(o))), "world obstacle") for o in extra]
    return [(c, tag_task_atoms(c, world), origin) for c, origin in parts]


def refinement_balls(parts: list[Part], world: World) -> list[Ball]:
    """The spheres whose crossings and closest approaches the geometric interpolation inserts (all of them)."""
    return list(dict.fromkeys(atom_balls([p[1] for p in parts], world).values()))


def trace_notes(
    t0: float, coarse: str | None, origin: float = 0.0, end: float | None = None, hrz: float | None = None
) -> tuple[str, ...]:
    """The notes of a verdict: a log whose clock is not 0 at its first sample, a trace far longer than
    the formula's horizon (stamps that are not seconds), a sampling too coarse for the geometry."""
    notes: list[str] = []
    first = origin + t0
    if first != 0.0:
        notes.append(
            f"the trace starts at t0 = {_stamp_text(first)} s, not 0: the formula is checked from its first "
            "sample (every window is relative to t0), and times are shown relative to t0 with the stamp beside them"
        )
    if end is not None and hrz is not None:
        long = _long_trace(end - t0, hrz)
        if long is not None:
            notes.append(long)
    unit = _epoch_unit(first)
    if unit is not None:
        notes.append(unit)
    if coarse is not None:
        notes.append(coarse)
    return tuple(notes)


def _stamp_text(t: float) -> str:
    """A stamp to the microsecond, without trailing zeros (``1734567890.025``, not ``…0.0249999``)."""
    return f"{t:.6f}".rstrip("0").rstrip(".")


#: A trace this many times longer than the formula's (decision) horizon is suspicious: its stamps are
#: likely not seconds.
LONG_TRACE = 100.0


def _long_trace(length: float, hrz: float) -> str | None:
    """The warning for a trace far longer than the horizon (a log stamped in milliseconds read as seconds)."""
    if not (math.isfinite(hrz) and hrz > 0.0 and length > LONG_TRACE * hrz):
        return None
    ratio = length / hrz
    scale = next(
        (
            f"{s:g} ({what})"
            for s, what in ((1e-3, "milliseconds"), (1e-6, "microseconds"), (1e-9, "nanoseconds"))
            if length * s <= LONG_TRACE * hrz
        ),
        "1e-9 (nanoseconds)",
    )
    return (
        f"the trace lasts {_fmt(length)} s, {ratio:.0f}× the formula's horizon of {_fmt(hrz)} s: if its stamps "
        f"are not seconds, give their unit with --time-scale, e.g. --time-scale {scale}"
    )


def _epoch_unit(first: float) -> str | None:
    """A first stamp that looks like milliseconds, microseconds or nanoseconds since 1970, read as seconds."""
    for scale, what in ((1e-3, "milliseconds"), (1e-6, "microseconds"), (1e-9, "nanoseconds")):
        if 9.4e8 <= first * scale <= 4.2e9:  # 2000 to 2100, in seconds since 1970
            return (
                f"the first stamp, {number_text(first)}, looks like {what} since 1970 read as seconds: "
                f"give --time-scale {scale:g}"
            )
    return None


def assemble(
    phi: Formula,
    results: tuple[ConjunctVerdict, ...],
    t0: float,
    end: float,
    interpolation: str,
    notes: tuple[str, ...],
    origin: float = 0.0,
) -> Verdict:
    """The overall verdict of the conjuncts' (see :class:`Verdict` for the robustness convention)."""
    sat: bool | None
    if any(r.satisfied is False for r in results):
        sat = False
    elif all(r.satisfied is True for r in results):
        sat = True
    else:
        sat = None
    rob = min((r.robustness for r in results), default=math.inf)
    low = min((r.robustness_bounds[0] for r in results), default=math.inf)
    high = min((r.robustness_bounds[1] for r in results), default=math.inf)
    return Verdict(
        sat,
        rob,
        horizon(phi),
        horizon(phi, unbounded_safety=True),
        t0,
        end,
        results,
        interpolation,
        notes,
        (low, high),
        origin,
    )


def conjunct_verdict(
    part: Part,
    traj: Trajectory,
    world: World,
    interpolation: Interpolation,
    balls: list[Ball] | None = None,
    labelled: bool | None = None,
    refined: Refined | None = None,
    clock: Clock | None = None,
) -> ConjunctVerdict:
    """The verdict of one conjunct on ``traj`` (its atoms refined with ``balls``: all the formula's;
    ``labelled``: whether the log ``traj`` is part of has mode labels, see ``atom_signals_of``; ``clock``:
    how times are shown, by default relative to ``traj``'s first sample)."""
    original, tagged, origin = part
    atoms = atom_signals_of([tagged], traj, world, interpolation, balls, labelled, refined)
    shown = clock if clock is not None else Clock(float(traj.t[0]), traj.origin)
    ctx = _Ctx(atoms, (float(traj.t[0]), float(traj.t[-1])), traj, world, {}, shown)
    try:
        return _conjunct(original, tagged, origin, ctx)
    finally:
        # the monitor's recursive closures are reference cycles that hold the atom mapping until the
        # garbage collector runs: emptied here, the signals are freed now, before the next conjunct's
        atoms.clear()
        ctx.memo.clear()


def _check(phi: Formula, traj: Trajectory, world: World, interpolation: Interpolation) -> Verdict:
    """The conjuncts one by one on one refinement of the trace (made once, with every sphere): each
    conjunct builds only its own atoms, and they are freed before the next, so the memory in use is the
    refined trace plus one conjunct's signals (the atoms and the verdict are those of building them all)."""
    if traj.dimension != world.dimension:
        raise TrajectoryError(f"the trajectory has dimension {traj.dimension}, the world {world.dimension}")
    parts = conjunct_parts(phi, world)
    balls = atom_balls([p[1] for p in parts], world)  # every unknown atom refused before any work
    if interpolation not in ("geometric", "robustness"):
        raise ValueError(f"unknown interpolation {interpolation!r}")
    t0, end = float(traj.t[0]), float(traj.t[-1])
    coarse = coarse_sampling(traj, [(base_name(n), b) for n, b in balls.items()], interpolation)
    refined = refine(traj, list(dict.fromkeys(balls.values()))) if interpolation == "geometric" else None
    labelled = any(traj.mode)
    results = tuple(
        conjunct_verdict(part, traj, world, interpolation, labelled=labelled, refined=refined)
        for part in parts
    )
    notes = trace_notes(t0, coarse, traj.origin, end, horizon(phi, unbounded_safety=True))
    return assemble(phi, results, t0, end, interpolation, notes, traj.origin)


@dataclass(frozen=True)
class _Ctx:
    atoms: Mapping[str, Signal]
    domain: tuple[float, float]
    traj: Trajectory
    world: World
    memo: dict[tuple[str, Completion], IntervalSet]
    clock: Clock = Clock()

    def sat(self, f: Formula) -> IntervalSet:
        return satisfaction(f, self.atoms, "finite", self.domain, self.memo)

    def window(self, itv: Interval) -> IntervalSet:
        t0, end = self.domain
        return IntervalSet.of([(t0 + itv.lo, itv.lo_closed, t0 + itv.hi, itv.hi_closed)], t0, end)


def _conjunct(original: Formula, tagged: Formula, origin: str, ctx: _Ctx) -> ConjunctVerdict:
    ev = evaluate(tagged, ctx.atoms, ctx.domain, ctx.memo)
    t0, end = ctx.domain
    satisfied, status = conjunct_status(tagged, ev, t0, end, ctx.clock)
    return conjunct_result(
        (original, tagged, origin), ev, satisfied, status, t0, end, _explain(tagged, ev, satisfied, ctx)
    )


def conjunct_status(
    tagged: Formula, ev: Evaluation, t0: float, end: float, clock: Clock | None = None
) -> tuple[bool | None, str]:
    """Satisfied / violated when both completions agree, ``holds on [t0, T]`` when only an unbounded
    safety obligation is open (times relative to the first sample), else undecided (module docstring)."""
    if ev.decided:
        return ev.pessimistic, SATISFIED if ev.pessimistic else VIOLATED
    if ev.finite and horizon(tagged, unbounded_safety=True) <= end - t0:
        c = clock or Clock(t0)
        return True, f"holds on [{c.rel(t0)}, {c.rel(end)}]"
    return None, UNDECIDED


def conjunct_result(
    part: Part,
    ev: Evaluation,
    satisfied: bool | None,
    status: str,
    t0: float,
    end: float,
    explained: Explained,
) -> ConjunctVerdict:
    """A conjunct's verdict from its evaluation and its explanation."""
    original, _, origin = part
    first_failure, witness, why = explained
    if satisfied is None:
        why = f"{_short_of(t0, end, ev.horizon)}; on the trace so far: {why}"
    return ConjunctVerdict(
        text=to_text(original) + (" (world obstacle)" if origin != "spec" else ""),
        span=original.span,
        status=status,
        satisfied=satisfied,
        robustness=ev.robustness,
        robustness_bounds=(ev.low, ev.high),
        horizon=ev.horizon,
        first_failure=first_failure,
        witness=witness,
        explanation=why,
        origin=origin,
    )


# ------------------------------------------------------------------------------------------------ explanations


def _first(s: IntervalSet) -> float | None:
    return s.pieces[0][0] if s.pieces else None


def _name(f: Formula) -> str:
    """A phrase for a formula in an explanation (task atoms print as the region's name)."""
    return to_text(_untag(f))


def _untag(f: Formula) -> Formula:
    """``f`` with task occurrences ``A^q`` renamed back to ``A``."""
    match f:
        case Prop(name):
            return replace(f, name=base_name(name))
        case Const():
            return f
        case Not(arg) | Always(_, arg) | Eventually(_, arg):
            return replace(f, arg=_untag(arg))
        case And(args) | Or(args):
            return replace(f, args=tuple(_untag(a) for a in args))
        case Implies(lhs, rhs) | Until(lhs, _, rhs):
            return replace(f, lhs=_untag(lhs), rhs=_untag(rhs))
    assert_never(f)


def _is_task(f: Formula) -> str | None:
    """The region whose task ``f`` observes: ``A^q`` or ``G_I A^q``; else None."""
    if isinstance(f, Always):
        f = f.arg
    if isinstance(f, Prop) and f.name.endswith(TASK_SUFFIX):
        return base_name(f.name)
    return None


def _deadline(itv: Interval, t0: float, clock: Clock | None = None) -> str:
    if math.isinf(itv.hi):
        return "no deadline"
    c = clock or Clock(t0)
    return f"deadline {number_text(itv.hi)} s" + (f" (stamp {c.stamp(t0 + itv.hi)} s)" if c.stamped else "")


def _explain(
    f: Formula, ev: Evaluation, satisfied: bool | None, ctx: _Ctx
) -> tuple[float | None, float | None, str]:
    t0, end = ctx.domain
    rho = ev.robustness
    match f:
        case Always(itv, Not(Prop(name))) if name in ctx.world.obstacles:
            return _explain_obstacle(itv, name, satisfied, ctx)
        case Always(itv, arg):
            first = _first(ctx.window(itv).intersect(ctx.sat(arg).complement()))
            return always_text(arg, itv, t0, end, first, satisfied, rho, ctx.clock)
        case Eventually(itv, arg):
            w = _first(ctx.window(itv).intersect(ctx.sat(arg)))
            return eventually_text(arg, itv, t0, end, w, satisfied, rho, ctx.clock)
        case Until(lhs, itv, rhs):
            return _explain_until(lhs, itv, rhs, ev, satisfied, ctx)
        case _:
            verdict = {True: "holds", False: "fails", None: "is undecided"}[satisfied]
            return None, None, f"{_name(f)} {verdict} at t = {ctx.clock.at(t0)}, robustness {_fmt(rho)}"


def always_text(
    arg: Formula,
    itv: Interval,
    t0: float,
    end: float,
    first: float | None,
    satisfied: bool | None,
    rho: float,
    clock: Clock | None = None,
) -> Explained:
    """(first failure, witness, explanation) of ``G_I arg`` from the first time ``arg`` fails in the window."""
    c = clock or Clock(t0)
    span = f"[{c.rel(t0 + itv.lo)}, {c.rel(min(t0 + itv.hi, end))}]"
    if first is not None:
        return first, None, f"{_name(arg)} fails at t = {c.at(first)} (window {interval_text(itv)})"
    if satisfied is None:
        return (
            None,
            None,
            (
                f"{_name(arg)} holds on {span} s so far; the window runs to {_fmt(itv.hi)} s, after "
                f"the end of the trace"
            ),
        )
    return None, None, f"{_name(arg)} holds on {span} s, margin {_fmt(rho)}"


def eventually_text(
    arg: Formula,
    itv: Interval,
    t0: float,
    end: float,
    w: float | None,
    satisfied: bool | None,
    rho: float,
    clock: Clock | None = None,
) -> Explained:
    """(first failure, witness, explanation) of ``F_I arg`` from the first time ``w`` it holds in the window."""
    c = clock or Clock(t0)
    task = _is_task(arg)
    what = f"{task}'s task ({_name(arg)})" if task else _name(arg)
    verb = "first entered" if isinstance(arg, Prop) else "first holds"
    if w is not None:
        return None, w, f"{what} {verb} at t = {c.at(w)} ({_deadline(itv, t0, c)}), margin {_fmt(rho)}"
    if satisfied is False:
        dl = t0 + itv.hi if math.isfinite(itv.hi) else end
        return (
            dl,
            None,
            (
                f"{what} does not hold within {interval_text(itv)} s ({_deadline(itv, t0, c)} passed), "
                f"robustness {_fmt(rho)}"
            ),
        )
    return (
        None,
        None,
        (f"{what} has not held by the end of the trace (T = {c.at(end)}, {_deadline(itv, t0, c)})"),
    )


def _explain_obstacle(
    itv: Interval, name: str, satisfied: bool | None, ctx: _Ctx
) -> tuple[float | None, float | None, str]:
    t0, end = ctx.domain
    rho = ctx.atoms[name]  # obstacle robustness r - ‖x - c‖ at the samples (positive inside)
    t = rho.t
    inside = (t >= t0 + itv.lo) & (t <= t0 + itv.hi)
    if not bool(inside.any()):
        return obstacle_text(name, itv, None, None, None, ctx.clock)
    clearance = -rho.v
    k = int(np.flatnonzero(inside)[np.argmin(clearance[inside])])
    first = _first(ctx.window(itv).intersect(ctx.sat(Prop(name))))
    return obstacle_text(name, itv, first, float(clearance[k]), float(t[k]), ctx.clock)


def obstacle_text(
    name: str,
    itv: Interval,
    first: float | None,
    clearance: float | None,
    at: float | None,
    clock: Clock | None = None,
) -> Explained:
    """(first failure, witness, explanation) of ``G_I ¬O``: the first entry, the minimum clearance and when.

    ``clearance`` and ``at`` are None when no point of the trace lies in the window.
    """
    if clearance is None or at is None:
        return None, None, f"obstacle {name}: the window {interval_text(itv)} is after the end of the trace"
    c = clock or Clock()
    if first is not None:
        return (
            first,
            None,
            f"obstacle {name} entered at t = {c.at(first)}; deepest {_fmt(-clearance)} inside at t = {c.at(at)}",
        )
    rel = at - c.t0
    when = f"{rel:.3g}" if abs(rel) < 1e3 else _t(rel)
    stamp = f" (stamp {c.stamp(at)} s)" if c.stamped else ""
    return (
        None,
        None,
        f"obstacle {name}: minimum clearance {clearance:.3g} of the centre at t = {when} s{stamp}",
    )


def _explain_until(
    lhs: Formula, itv: Interval, rhs: Formula, ev: Evaluation, satisfied: bool | None, ctx: _Ctx
) -> tuple[float | None, float | None, str]:
    t0, end = ctx.domain
    s_lhs = ctx.sat(lhs)
    s_rhs = ctx.sat(rhs)
    first_piece = s_lhs.pieces[0] if s_lhs.pieces and s_lhs.contains(t0) else None
    lhs_fails = t0 if first_piece is None else first_piece[2]
    if first_piece is not None and math.isclose(lhs_fails, end) and first_piece[3]:
        lhs_fails_at: float | None = None  # the left side holds to the end of the trace
    else:
        lhs_fails_at = lhs_fails
    held = IntervalSet((first_piece,), t0, end) if first_piece else IntervalSet.empty(t0, end)
    witness = _first(ctx.window(itv).intersect(s_rhs).intersect(held))
    task = _is_task(rhs)
    if task:
        goal, goal_not, goal_yet = (
            f"{task}'s task began",
            f"{task}'s task did not begin",
            f"{task}'s task has not begun",
        )
    else:
        r = _name(rhs)
        goal, goal_not, goal_yet = f"{r} held", f"{r} did not hold", f"{r} has not held"
    if isinstance(lhs, Not) and isinstance(lhs.arg, Prop):
        broke = f"{base_name(lhs.arg.name)} entered"
        kept = f"{base_name(lhs.arg.name)} avoided until then"
    else:
        broke = f"{_name(lhs)} failed"
        kept = f"{_name(lhs)} held until then"
    if witness is not None:
        return (
            None,
            witness,
            (
                f"{goal} at t = {ctx.clock.at(witness)} ({_deadline(itv, t0, ctx.clock)}), {kept}; "
                f"margin {_fmt(ev.robustness)}"
            ),
        )
    deadline = t0 + itv.hi if math.isfinite(itv.hi) else math.inf
    if lhs_fails_at is not None and lhs_fails_at <= min(deadline, end):
        first_goal = _first(s_rhs.intersect(ctx.window(itv)))
        later = f" (first at t = {ctx.clock.at(first_goal)})" if first_goal is not None else ""
        return lhs_fails_at, None, f"{broke} at t = {ctx.clock.at(lhs_fails_at)}, before {goal}{later}"
    if satisfied is False:
        return (
            (deadline if math.isfinite(deadline) else None),
            None,
            (f"{goal_not} within {interval_text(itv)} s ({_deadline(itv, t0, ctx.clock)} passed)"),
        )
    return (
        None,
        None,
        f"{goal_yet} by the end of the trace (T = {ctx.clock.at(end)}, {_deadline(itv, t0, ctx.clock)})",
    )
