"""Online monitoring: the verdict of a log while it is being written, conjunct by conjunct.

Responsibility: samples in, decisions out. :class:`OnlineMonitor` takes samples in blocks
(:meth:`~OnlineMonitor.feed`), reports each conjunct's verdict the moment the samples decide it (a
:class:`Decision`: satisfied or violated, when, and the robustness bound known then), and at the end
(:meth:`~OnlineMonitor.finish`) returns the :class:`~mitlnav.check.verdict.Verdict` that
:func:`~mitlnav.check.verdict.check` gives on the whole log: the same conjuncts, statuses, times,
explanations and robustness (the same exact dense-time semantics, docs/semantics.md).

Memory is bounded by the formula's horizon (docs/semantics.md §5), conjunct by conjunct:

* a conjunct of finite horizon H needs the samples of ``[t0, t0 + H]``; its verdict is then final and
  they are released (it is decided earlier, often: when both completions of the future agree);
* ``G_I ψ`` and ``F_I ψ`` with ``I = <a, ∞)`` and ψ of finite horizon h (``G ¬O``: h = 0) are
  evaluated in segments: ψ's value at t is final once the trace reaches ``t + h``, so the monitor keeps
  the last h seconds of samples (and one block) and carries the infimum (supremum) of ψ's robustness,
  the first failure (witness) and, for an obstacle, the minimum clearance;
* any other unbounded conjunct (an unbounded ``U``, an unbounded window inside another operator) keeps
  every sample; :attr:`OnlineMonitor.unbounded_memory` names them.

Samples are processed in blocks of ``block`` samples (or when :meth:`~OnlineMonitor.flush` is
called: the CLI does so whenever its input is idle), so the cost per sample is that of the batch
check; a conjunct of finite horizon is re-examined each time its samples grow by half.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.check import signals as sg
from mitlnav.check.atoms import (
    TASK_SUFFIX,
    Interpolation,
    Refined,
    atom_balls,
    atom_signals_of,
    base_name,
    coarse_text,
    refine,
    smallest_ball,
)
from mitlnav.check.monitor import (
    Completion,
    Evaluation,
    robustness,
    robustness_at,
    satisfaction,
    satisfied_at,
)
from mitlnav.check.signals import IntervalSet
from mitlnav.check.verdict import (
    SATISFIED,
    VIOLATED,
    Clock,
    ConjunctVerdict,
    Explained,
    Part,
    Verdict,
    always_text,
    assemble,
    conjunct_parts,
    conjunct_result,
    conjunct_status,
    conjunct_verdict,
    eventually_text,
    obstacle_text,
    refinement_balls,
    trace_notes,
)
from mitlnav.errors import MitlError
from mitlnav.mitl.passes import atoms as atom_names
from mitlnav.mitl.passes import horizon
from mitlnav.mitl.printer import to_text
from mitlnav.mitl.syntax import Always, Eventually, Formula, Interval, Not, Prop
from mitlnav.trajectory import LABEL_FORMS, Trajectory, parse_mode_label
from mitlnav.world.model import MAX_LENGTH, Ball, World

__all__ = ["Decision", "OnlineMonitor"]


@dataclass(frozen=True)
class Decision:
    """A conjunct decided by the samples so far.

    ``at`` is the latest sample the monitor had seen; ``when`` the time that decides it (the witness of
    an ``F`` or ``U``, the first failure of a ``G``), when there is one; ``bounds`` the robustness
    interval known at that moment (it narrows to the final value once the horizon is covered).
    """

    index: int
    text: str
    line: int
    satisfied: bool
    at: float
    when: float | None
    bounds: tuple[float, float]
    explanation: str
    clock: Clock = Clock()

    def render(self) -> str:
        mark = "ok  " if self.satisfied else "FAIL"
        where = f"line {self.line}: " if self.line else ""
        status = SATISFIED if self.satisfied else VIOLATED
        lo, hi = self.bounds
        if lo == hi:
            rob = f"robustness {_fmt(lo)}"
        elif self.satisfied:
            rob = f"robustness ≥ {_fmt(lo)}" if math.isinf(hi) else f"robustness in [{_fmt(lo)}, {_fmt(hi)}]"
        else:
            rob = f"robustness ≤ {_fmt(hi)}" if math.isinf(lo) else f"robustness in [{_fmt(lo)}, {_fmt(hi)}]"
        when = f" at t = {self.clock.at(self.when)}" if self.when is not None else ""
        return f"t = {self.clock.rel(self.at)} s  {mark} {where}{self.text}: {status}{when}, {rob}: {self.explanation}"

    def to_json(self) -> dict[str, Any]:
        return {
            "conjunct": self.index,
            "text": self.text,
            "line": self.line or None,
            "satisfied": self.satisfied,
            "status": SATISFIED if self.satisfied else VIOLATED,
            "at": self.at,
            "when": self.when,
            "robustness_bounds": [_num(self.bounds[0]), _num(self.bounds[1])],
            "explanation": self.explanation,
        }


def _fmt(v: float) -> str:
    return f"{v:.4g}" if math.isfinite(v) else ("inf" if v > 0 else "-inf")


def _num(v: float) -> float | str:
    return float(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")


@dataclass
class _Finite:
    """A conjunct checked on a prefix of the trace: of finite horizon (or, ``whole``, needing all of it)."""

    index: int
    part: Part
    horizon: float
    final: ConjunctVerdict | None = None
    decided: bool = False
    seen: int = 0  # the longest prefix (samples from t0) known not to decide it


@dataclass
class _Segments:
    """``G_I ψ`` / ``F_I ψ`` with an unbounded window, ψ of finite horizon h: evaluated segment by segment."""

    index: int
    part: Part
    always: bool
    itv: Interval
    arg: Formula
    h: float
    cursor: float  # values of ψ before it are accumulated (absolute time)
    closed: bool  # whether the cursor itself is still to be counted
    started: bool = False
    acc: float = math.nan
    first: float | None = None  # first failure (G) or witness (F)
    obstacle: str | None = None
    clearance: float | None = None
    clearance_at: float | None = None
    decided: bool = False
    seen: int = 0  # samples (counted from t0) known not to decide it


@dataclass
class _Steps:
    """The coarse-sampling statistics, sample by sample (as :func:`~mitlnav.check.atoms.coarse_sampling`)."""

    radius: float
    name: str
    count: int = 0
    longest: float = -1.0
    span: tuple[float, float] = (0.0, 0.0)


@dataclass
class OnlineMonitor:
    """Check a log while it is written (module docstring): :meth:`feed`, :meth:`flush`, :meth:`finish`.

    Parameters
    ----------
    phi : Formula
        The formula as parsed (its top-level ``∧`` gives the conjuncts, as in ``check``).
    world : World
    interpolation : {"geometric", "robustness"}
        As :func:`mitlnav.check.verdict.check`.
    block : int
        Samples gathered before they are processed (``flush`` processes at once).
    labelled : bool, optional
        Whether the log has mode labels (False: a log without a mode column). ``check`` observes tasks
        only in a log with at least one label; while that is unknown (None, and no label seen yet),
        conjuncts with task atoms wait (their samples are kept).
    """

    phi: Formula
    world: World
    interpolation: Interpolation = "geometric"
    block: int = 16384
    labelled: bool | None = None
    origin: float = 0.0
    _parts: list[Part] = field(init=False)
    _balls: list[Ball] = field(init=False)
    _finite: list[_Finite] = field(init=False)
    _segments: list[_Segments] = field(init=False)
    _t: NDArray[np.float64] = field(init=False)
    _x: NDArray[np.float64] = field(init=False)
    _modes: list[str] = field(init=False)
    _rt: NDArray[np.float64] = field(init=False)  # the buffer refined (geometric interpolation)
    _rx: NDArray[np.float64] = field(init=False)
    _rmodes: list[str] = field(init=False)
    _zeros: list[NDArray[np.float64]] = field(init=False)
    _tasks: set[int] = field(init=False)
    _pending: int = field(init=False, default=0)
    _t0: float | None = field(init=False, default=None)
    _steps: _Steps | None = field(init=False, default=None)
    _results: dict[int, ConjunctVerdict] = field(init=False, default_factory=dict)
    samples: int = field(init=False, default=0)
    peak_buffer: int = field(init=False, default=0)
    _base: int = field(init=False, default=0)  # samples trimmed from the front of the buffer
    _labelled_from: int | None = field(init=False, default=None)  # the first sample with a mode label

    def __post_init__(self) -> None:
        if self.interpolation not in ("geometric", "robustness"):
            raise ValueError(f"unknown interpolation {self.interpolation!r}")
        self._parts = conjunct_parts(self.phi, self.world)
        self._balls = refinement_balls(self._parts, self.world)  # raises SpecError on an unknown name
        named = [(base_name(n), b) for n, b in atom_balls([p[1] for p in self._parts], self.world).items()]
        if named:
            name, small = smallest_ball(named)
            self._steps = _Steps(small.radius, name)
        self._finite, self._segments = [], []
        self._tasks = {
            i for i, p in enumerate(self._parts) if any(n.endswith(TASK_SUFFIX) for n in atom_names(p[1]))
        }
        for i, part in enumerate(self._parts):
            tagged = part[1]
            hrz = horizon(tagged)
            if math.isfinite(hrz):
                self._finite.append(_Finite(i, part, hrz))
            elif isinstance(tagged, Always | Eventually) and not tagged.interval.bounded:
                h = horizon(tagged.arg)
                if math.isfinite(h):
                    seg = _Segments(
                        i, part, isinstance(tagged, Always), tagged.interval, tagged.arg, h, 0.0, True
                    )
                    seg.acc = math.inf if seg.always else -math.inf
                    if seg.always and isinstance(tagged.arg, Not) and isinstance(tagged.arg.arg, Prop):
                        if tagged.arg.arg.name in self.world.obstacles:
                            seg.obstacle = tagged.arg.arg.name
                    self._segments.append(seg)
                    continue
                self._finite.append(_Finite(i, part, math.inf))
            else:
                self._finite.append(_Finite(i, part, math.inf))
        self._t = np.empty(0)
        self._x = np.empty((0, self.world.dimension))
        self._modes = []
        self._rt, self._rx, self._rmodes = self._t, self._x, []
        self._zeros = [np.empty(0) for _ in self._balls]

    # ------------------------------------------------------------------------------------------ input
    @property
    def clock(self) -> Clock:
        """How times are shown: relative to the first sample, with the log's stamp beside them."""
        return Clock(self._t0 if self._t0 is not None else 0.0, self.origin)

    @property
    def unbounded_memory(self) -> tuple[str, ...]:
        """The conjuncts whose check keeps every sample (no finite horizon, not ``G``/``F`` of a bounded ψ)."""
        return tuple(to_text(f.part[0]) for f in self._finite if math.isinf(f.horizon))

    @property
    def buffered(self) -> int:
        """Samples held now."""
        return int(self._t.shape[0])

    def feed(
        self, t: ArrayLike, x: ArrayLike, modes: tuple[str, ...] | list[str] | None = None
    ) -> list[Decision]:
        """Add samples (times increasing, after the last one); returns the conjuncts decided by them."""
        ta = np.asarray(t, dtype=float).reshape(-1)
        xa = (
            np.asarray(x, dtype=float).reshape(ta.shape[0], -1)
            if ta.shape[0]
            else np.empty((0, self.world.dimension))
        )
        labels = [""] * ta.shape[0] if modes is None else [str(m) for m in modes]
        if ta.shape[0] == 0:
            return []
        if xa.shape[1] != self.world.dimension:
            raise MitlError(f"samples have dimension {xa.shape[1]}, the world {self.world.dimension}")
        if len(labels) != ta.shape[0]:
            raise MitlError(f"{len(labels)} mode labels for {ta.shape[0]} samples")
        if not (bool(np.isfinite(ta).all()) and bool(np.isfinite(xa).all())):
            raise MitlError("times and positions must be finite")
        if bool((np.abs(xa) > MAX_LENGTH).any()):
            raise MitlError(f"a position is beyond the largest supported length, {MAX_LENGTH:g} m")
        both = np.concatenate((self._t[-1:], ta))
        if not bool(np.all(both[1:] > both[:-1])):
            k = int(np.argmin(both[1:] > both[:-1]))
            raise MitlError(f"time does not increase: t = {both[k + 1]!r} after t = {both[k]!r}")
        for m in set(labels):
            if m and parse_mode_label(m) is None:
                raise MitlError(f"mode {m!r} is not a mode name (expected {LABEL_FORMS}, or empty)")
        if any(labels):
            if self.labelled is False:
                raise MitlError("mode labels given to a monitor of a log without labels")
            self.labelled = True
            if self._labelled_from is None:
                self._labelled_from = self.samples + next(i for i, m in enumerate(labels) if m)
        if self._t0 is None:
            self._t0 = float(ta[0])
        self._count_steps(np.concatenate((self._x[-1:], xa)), both)
        if self.interpolation == "geometric":
            self._refine(ta, xa, labels)
        self._t = np.concatenate((self._t, ta))
        self._x = np.concatenate((self._x, xa))
        self._modes.extend(labels)
        self.samples += ta.shape[0]
        self.peak_buffer = max(self.peak_buffer, self.buffered)
        self._pending += ta.shape[0]
        return self._flush(force=False) if self._pending >= self.block else []

    def _refine(self, t: NDArray[np.float64], x: NDArray[np.float64], labels: list[str]) -> None:
        """Refine the new segments (from the last sample on) once; slices of the result serve every conjunct."""
        head = 1 if self.buffered else 0
        chunk = Trajectory(
            np.concatenate((self._t[-1:], t)), np.concatenate((self._x[-1:], x)), (*self._modes[-1:], *labels)
        )
        ref = refine(chunk, self._balls)
        self._rt = np.concatenate((self._rt, ref.traj.t[head:]))
        self._rx = np.concatenate((self._rx, ref.traj.x[head:]))
        self._rmodes.extend(ref.traj.mode[head:])
        self._zeros = [np.concatenate((z, c)) for z, c in zip(self._zeros, ref.crossings, strict=True)]

    def _count_steps(self, x: NDArray[np.float64], t: NDArray[np.float64]) -> None:
        st = self._steps
        if st is None or x.shape[0] < 2:
            return
        d = np.diff(x, axis=0)
        step = np.sqrt(np.einsum("ij,ij->i", d, d))
        st.count += int(np.count_nonzero(step > st.radius))
        k = int(np.argmax(step))
        if step[k] > st.longest:
            st.longest, st.span = float(step[k]), (float(t[k]), float(t[k + 1]))

    def flush(self) -> list[Decision]:
        """Process the samples gathered so far (the CLI calls it whenever its input is idle): every
        conjunct is examined on all of them."""
        return self._flush(force=True)

    def _flush(self, force: bool) -> list[Decision]:
        if self._pending == 0 or self.buffered < 2:
            return []
        self._pending = 0
        return self._step(final=False, force=force)

    def finish(self) -> Verdict:
        """The verdict of the whole log (the same as ``check``'s on it); the monitor takes no more samples."""
        if self._t0 is None or self.samples < 2:
            raise MitlError(
                f"a trajectory needs at least two samples to be checked, this one has {self.samples}"
            )
        self._step(final=True)
        t0, end = self._t0, float(self._t[-1])
        results = tuple(self._results[i] for i in range(len(self._parts)))
        coarse = None
        if self._steps is not None:
            st = self._steps
            coarse = coarse_text(
                st.count, st.longest, st.span[0], st.span[1], st.name, st.radius, self.interpolation
            )
        notes = trace_notes(t0, coarse, self.origin, end, horizon(self.phi, unbounded_safety=True))
        return assemble(self.phi, results, t0, end, self.interpolation, notes, self.origin)

    # ------------------------------------------------------------------------------------------ work
    def _slice(self, start: int, stop: int | None = None) -> tuple[Trajectory, Refined | None]:
        """Samples ``start:stop`` of the buffer, and their refinement (the shared one, sliced)."""
        stop = self.buffered if stop is None else stop
        if self.interpolation != "geometric":
            return Trajectory(self._t[start:stop], self._x[start:stop], tuple(self._modes[start:stop])), None
        lo, hi = float(self._t[start]), float(self._t[stop - 1])
        i = int(np.searchsorted(self._rt, lo, side="left"))
        j = int(np.searchsorted(self._rt, hi, side="right"))
        traj = Trajectory(self._rt[i:j], self._rx[i:j], tuple(self._rmodes[i:j]))
        zeros = tuple(z[(z >= lo) & (z <= hi)] for z in self._zeros)
        return traj, Refined(traj, tuple(self._balls), zeros, 0)

    def _decision(self, i: int, cv: ConjunctVerdict, at: float) -> Decision:
        when = cv.witness if cv.satisfied else cv.first_failure
        return Decision(
            i,
            cv.text,
            cv.span.line,
            bool(cv.satisfied),
            at,
            when,
            cv.robustness_bounds,
            cv.explanation,
            self.clock,
        )

    def _waits(self, index: int, final: bool) -> bool:
        """Whether a conjunct with task atoms waits for the log to show whether it has mode labels."""
        return self.labelled is None and not final and index in self._tasks

    def _step(self, final: bool, force: bool = True) -> list[Decision]:
        """Examine the conjuncts on the samples so far; the decisions they make, each at the first sample
        that makes it (:meth:`_first_deciding`), sorted by that sample and then by conjunct.

        A conjunct of finite horizon is examined when its samples have grown by a quarter (or when
        ``force``, or when another conjunct is decided: so that every decision up to the last sample is
        found in this step, and the order of the output does not depend on the blocks)."""
        found: list[tuple[int, int, Decision]] = []
        if self.buffered < 2:
            return []
        if final and self.labelled is None:
            self.labelled = False  # no label in the whole log: check reads it as unlabelled
        t0 = self._t0 if self._t0 is not None else float(self._t[0])
        end = float(self._t[-1])
        n = self.samples
        later: list[_Finite] = []
        for c in self._finite:
            if c.final is not None or self._waits(c.index, final):
                continue
            if math.isfinite(c.horizon) and end >= t0 + c.horizon and not final:
                stop = int(np.searchsorted(self._t, t0 + c.horizon, side="left")) + 1
                c.final = self._verdict(c.part, *self._slice(0, stop))
                if not c.decided and c.final.status in (SATISFIED, VIOLATED):
                    found.append(self._finite_decision(c, stop))
            elif final:
                c.final = self._verdict(c.part, *self._slice(0))
            elif not c.decided:
                if force or n - c.seen >= max(2, c.seen // 4):
                    d = self._finite_check(c, t0)
                    if d is not None:
                        found.append(d)
                else:
                    later.append(c)
            if c.final is not None:
                self._results[c.index] = c.final
        for s in self._segments:
            if s.index in self._results or self._waits(s.index, final):
                continue
            made = self._segment(s, t0, end, final)
            if made is not None:
                found.append(made)
        if found:  # every conjunct examined on every sample: no decision up to the last one is left out
            for c in later:
                made = self._finite_check(c, t0)
                if made is not None:
                    found.append(made)
        for _, _, decision in found:
            self._mark(decision.index)
        self._trim(t0)
        return [decision for _, _, decision in sorted(found, key=lambda f: (f[0], f[1]))]

    def _mark(self, index: int) -> None:
        for c in self._finite:
            if c.index == index:
                c.decided = True
        for s in self._segments:
            if s.index == index:
                s.decided = True

    def _finite_check(self, c: _Finite, t0: float) -> tuple[int, int, Decision] | None:
        """``c`` on every sample so far: its decision if they decide it, else None (and ``seen`` moves on)."""
        n = self.buffered  # a conjunct of finite horizon keeps every sample from t0: n = samples
        if self._decides(c, t0, n):
            return self._finite_decision(c, n)
        c.seen = n
        return None

    def _finite_decision(self, c: _Finite, hi: int) -> tuple[int, int, Decision]:
        """The decision of ``c`` at the first prefix that decides it, in ``(seen, hi]`` (``hi`` decides)."""
        t0 = float(self._t[0])
        k = max(
            2, self._first_deciding(c.seen, hi, lambda m: self._decides(c, t0, m))
        )  # a trace has 2 samples
        if self._labelled_from is not None and c.index in self._tasks:
            k = max(k, self._labelled_from + 1)  # tasks are observed from the first labelled sample on
        cv = self._verdict(c.part, *self._slice(0, k))
        return k - 1, c.index, self._decision(c.index, cv, float(self._t[k - 1]))

    @staticmethod
    def _first_deciding(lo: int, hi: int, decides: Any) -> int:
        """The least prefix length in ``(lo, hi]`` that decides, given that ``hi`` does and ``lo`` does not
        (a decision stays made as the log grows: the completions of a longer prefix are completions of the
        shorter one, docs/semantics.md §7): bisection."""
        lo = max(lo, 1)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if decides(mid):
                hi = mid
            else:
                lo = mid
        return hi

    def _decides(self, c: _Finite, t0: float, m: int) -> bool:
        """Whether the first ``m`` samples decide ``c`` (both completions of the future agree)."""
        if m < 2:
            return False
        traj, refined = self._slice(0, m)
        end = float(traj.t[-1])
        if math.isfinite(c.horizon) and end - t0 >= c.horizon:
            return True
        atoms = atom_signals_of(
            [c.part[1]], traj, self.world, self.interpolation, self._balls, self.labelled, refined
        )
        dom = (t0, end)
        memo: dict[tuple[str, Completion], IntervalSet] = {}
        low = satisfied_at(c.part[1], atoms, t0, "low", dom, memo)
        return low == satisfied_at(c.part[1], atoms, t0, "high", dom, memo)

    def _verdict(self, part: Part, traj: Trajectory, refined: Refined | None) -> ConjunctVerdict:
        return conjunct_verdict(
            part, traj, self.world, self.interpolation, self._balls, self.labelled, refined, self.clock
        )

    def _trim(self, t0: float) -> None:
        need = self.buffered
        for c in self._finite:
            if c.final is None:
                need = 0
        for s in self._segments:
            if s.index in self._results:
                continue
            if not s.started:
                need = 0
            else:  # the sample before the cursor, and one more for the mode runs (a run is closed)
                need = min(need, max(0, int(np.searchsorted(self._t, s.cursor, side="right")) - 2))
        need = min(need, self.buffered - 2)
        if need > 0:
            self._base += need
            self._t = self._t[need:]
            self._x = self._x[need:]
            del self._modes[:need]
            if self.interpolation == "geometric":
                lo = float(self._t[0])
                i = int(np.searchsorted(self._rt, lo, side="left"))
                self._rt, self._rx = self._rt[i:], self._rx[i:]
                del self._rmodes[:i]
                self._zeros = [z[z >= lo] for z in self._zeros]

    def _segment(self, s: _Segments, t0: float, end: float, final: bool) -> tuple[int, int, Decision] | None:
        """Accumulate ψ on the part of the window that the samples now determine; first, whether the new
        samples decide the conjunct (with the completions of the future, at the first sample that does)."""
        decision = None
        if not final and not s.decided:
            n = self.buffered
            if self._segment_decides(s, t0, n):
                k = self._first_deciding(
                    max(1, s.seen - self._base), n, lambda m: self._segment_decides(s, t0, m)
                )
                if self._labelled_from is not None and s.index in self._tasks:
                    k = max(k, self._labelled_from + 1 - self._base)
                k = max(k, 2 - self._base)
                cv = self._segment_verdict(s, t0, k)
                decision = (self._base + k - 1, s.index, self._decision(s.index, cv, float(self._t[k - 1])))
            else:
                s.seen = self.samples
        if not s.started:
            s.cursor, s.closed = t0 + s.itv.lo, s.itv.lo_closed
            start = 0
        else:
            start = max(0, int(np.searchsorted(self._t, s.cursor, side="right")) - 2)
        det = end if final else end - s.h
        if not final and det < s.cursor:
            return decision
        traj, refined = self._slice(start)
        atoms = atom_signals_of(
            [s.part[1]], traj, self.world, self.interpolation, self._balls, self.labelled, refined
        )
        dom = (float(traj.t[0]), end)
        if final:
            self._results[s.index] = self._final_segment(s, atoms, dom, t0, end)
            return None
        self._accumulate(s, atoms, dom, s.cursor, det)
        s.started, s.cursor, s.closed = True, det, True
        return decision

    def _segment_verdict(self, s: _Segments, t0: float, m: int) -> ConjunctVerdict:
        """The conjunct's verdict on the first ``m`` samples of the buffer: what was accumulated, and the
        rest of the window with the completions of the future (the state ``s`` is not changed)."""
        probe = replace(s)
        if not probe.started:
            start = 0
        else:
            start = max(0, int(np.searchsorted(self._t, probe.cursor, side="right")) - 2)
        start = min(start, m - 2)
        traj, refined = self._slice(start, m)
        atoms = atom_signals_of(
            [s.part[1]], traj, self.world, self.interpolation, self._balls, self.labelled, refined
        )
        end = float(traj.t[-1])
        return self._final_segment(probe, atoms, (float(traj.t[0]), end), t0, end)

    def _segment_decides(self, s: _Segments, t0: float, m: int) -> bool:
        if m < 2:
            return False
        return self._segment_verdict(s, t0, m).status in (SATISFIED, VIOLATED)

    def _accumulate(
        self, s: _Segments, atoms: dict[str, sg.Signal], dom: tuple[float, float], a: float, b: float
    ) -> None:
        """ψ's infimum (G) or supremum (F), its first failure (witness) and the clearance on ``[a, b]``."""
        if b < a or (b == a and not s.closed):
            return
        rho = robustness(s.arg, atoms, "finite", dom)
        width = b - a
        if s.always:
            value = -_window_sup(sg.negate(rho), a, width, s.closed)
            s.acc = min(s.acc, value)
        else:
            s.acc = max(s.acc, _window_sup(rho, a, width, s.closed))
        if s.first is None:
            body = satisfaction(s.arg, atoms, "finite", dom)
            window = IntervalSet.of([(a, s.closed, b, True)], dom[0], dom[1])
            hits = window.intersect(body.complement() if s.always else body)
            if hits.pieces:
                s.first = hits.pieces[0][0]
        if s.obstacle is not None:
            sig = atoms[s.obstacle]
            inside = (sig.t >= a) & (sig.t <= b)
            if bool(inside.any()):
                clearance = -sig.v[inside]
                k = int(np.argmin(clearance))
                if s.clearance is None or clearance[k] < s.clearance:
                    s.clearance, s.clearance_at = float(clearance[k]), float(sig.t[inside][k])

    def _final_segment(
        self, s: _Segments, atoms: dict[str, sg.Signal], dom: tuple[float, float], t0: float, end: float
    ) -> ConjunctVerdict:
        """The conjunct's verdict: the accumulated part combined with the rest ``[cursor, ∞)`` of the window."""
        acc, first = s.acc, s.first
        if not s.started:
            s.cursor, s.closed = t0 + s.itv.lo, s.itv.lo_closed
        if s.cursor > end:  # the window begins after the samples: the conjunct itself, at t0
            at, tail = t0, s.part[1]
        else:  # the rest of the window, [cursor, ∞), as a window of its own
            rest = Interval(0.0, math.inf, s.closed, False)
            at, tail = s.cursor, (Always(rest, s.arg) if s.always else Eventually(rest, s.arg))
        modes: tuple[Completion, ...] = ("finite", "low", "high")
        vals = {m: robustness_at(tail, atoms, at, m, dom) for m in modes}
        sats = {m: satisfied_at(tail, atoms, at, m, dom) for m in modes}
        if s.cursor <= end:  # first failure (witness) and clearance on the rest, for the explanation
            self._accumulate(s, atoms, dom, s.cursor, end)
        comb = min if s.always else max
        done = first is not None  # the accumulated part alone decides (a failure of G, a witness of F)

        def sat_of(v: bool) -> bool:
            return (not done and v) if s.always else (done or v)

        ev = Evaluation(
            sat_of(sats["finite"]),
            sat_of(sats["low"]),
            sat_of(sats["high"]),
            comb(acc, vals["finite"]),
            comb(acc, vals["low"]),
            comb(acc, vals["high"]),
            horizon(s.part[1]),
        )
        satisfied, status = conjunct_status(s.part[1], ev, t0, end, self.clock)
        return conjunct_result(
            s.part, ev, satisfied, status, t0, end, self._explained(s, t0, end, satisfied, ev.robustness)
        )

    def _explained(
        self, s: _Segments, t0: float, end: float, satisfied: bool | None, rho: float | None = None
    ) -> Explained:
        value = s.acc if rho is None else rho
        if s.obstacle is not None:
            return obstacle_text(s.obstacle, s.itv, s.first, s.clearance, s.clearance_at, self.clock)
        if s.always:
            return always_text(s.arg, s.itv, t0, end, s.first, satisfied, value, self.clock)
        return eventually_text(s.arg, s.itv, t0, end, s.first, satisfied, value, self.clock)


def _window_sup(sig: sg.Signal, a: float, width: float, closed: bool) -> float:
    """``sup`` of ``sig`` over ``<a, a + width]`` (``[a, a]`` when the width is 0)."""
    if width == 0.0:
        return sig.at(a)
    return sg.window_value(sig, a, 0.0, width, closed, True)
