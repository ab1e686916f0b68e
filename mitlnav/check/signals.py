"""Exact dense-time values: piecewise-linear signals with jumps, and Boolean interval sets.

Responsibility: the two value types of the monitor and every operation on them that does not need
the formula. Input: sample times and values (numpy arrays); output: :class:`Signal` (a robustness
signal, Donzé–Ferrère–Maler CAV 2013) and :class:`IntervalSet` (a satisfaction signal,
Maler–Nickovic FORMATS 2004). :mod:`mitlnav.check.monitor` maps formulas onto these operations.

A :class:`Signal` on the domain ``[t0, T]`` is exact for piecewise-linear functions *with jumps*:
a value at every breakpoint plus, on every open segment between breakpoints, a linear function given by
its two one-sided limits. That is what task (Q) atoms need (region robustness on the closed activity
interval, ``-inf`` elsewhere, docs/semantics.md §2) and what open window ends need (``sup`` over
``(a, b)`` only sees one-sided limits at ``a`` and ``b``). Values may be ``±inf``; an infinite value on a
segment is constant there. ``tail`` is the value on ``(T, ∞)``: ``None`` means the future is unknown and
windows are truncated to the trace (finite-trace semantics); a number is a completion of the trace, used
for the pessimistic / optimistic verdicts (docs/semantics.md §7). Never hold the last value.

An :class:`IntervalSet` is a sorted tuple of disjoint, maximal intervals with open/closed ends (degenerate
``[t, t]`` allowed) inside ``[t0, end]``, where ``end`` is ``T`` (truncated) or ``inf`` (completed trace).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, overload

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Signal",
    "IntervalSet",
    "Piece",
    "constant",
    "from_samples",
    "negate",
    "minimum",
    "maximum",
    "shift",
    "eventually",
    "always",
    "until",
    "window_value",
    "until_start_value",
    "positive_set",
]

Array = NDArray[np.float64]
_INF = math.inf


@dataclass(frozen=True, eq=False)
class Signal:
    """A piecewise-linear signal with jumps on ``[t[0], t[-1]]`` (and a constant ``tail`` after it).

    Attributes
    ----------
    t : ndarray, shape (m,)
        Strictly increasing breakpoints, ``m >= 1``.
    v : ndarray, shape (m,)
        Value *at* each breakpoint.
    a, b : ndarray, shape (m - 1,)
        One-sided limits of the linear piece on the open segment ``(t[k], t[k+1])``: ``a[k]`` at
        ``t[k]+``, ``b[k]`` at ``t[k+1]-``. An infinite piece has ``a[k] == b[k]``.
    tail : float or None
        The value on ``(T, ∞)``, or ``None`` when the future is unknown (windows are truncated).
    """

    t: Array
    v: Array
    a: Array
    b: Array
    tail: float | None = None

    def __post_init__(self) -> None:
        for arr in (self.t, self.v, self.a, self.b):
            arr.setflags(write=False)

    @property
    def start(self) -> float:
        """The domain start ``t0``."""
        return float(self.t[0])

    @property
    def end(self) -> float:
        """The domain end ``T``."""
        return float(self.t[-1])

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def at(self, s: float) -> float:
        """The value at time ``s`` (the point value at a breakpoint, the linear piece inside a segment)."""
        if s > self.end:
            if self.tail is None:
                raise ValueError(
                    f"time {s} is after the end of the signal ({self.end}) and the tail is unknown"
                )
            return float(self.tail)
        if s < self.start:
            raise ValueError(f"time {s} is before the start of the signal ({self.start})")
        k = int(np.searchsorted(self.t, s, side="right")) - 1
        if self.t[k] == s:
            return float(self.v[k])
        return float(_lin(self.a[k], self.b[k], (s - self.t[k]) / (self.t[k + 1] - self.t[k])))


def _lin(a: Array | float, b: Array | float, frac: Array | float) -> Array:
    """``a + (b - a) f``: exact at ``f = 0``, at ``f = 1`` and on constant pieces (infinite ones included)."""
    a = np.asarray(a)
    b = np.asarray(b)
    f = np.asarray(frac)
    if a.ndim == 0 or a.shape != b.shape or a.shape != f.shape:
        with np.errstate(invalid="ignore"):
            out = a + (b - a) * f
        return np.where(f >= 1.0, b, np.where(a == b, a, out))
    # the same arithmetic in place, on equal-shape arrays: (b - a) f + a, then the exact cases
    with np.errstate(invalid="ignore"):
        out = np.subtract(b, a, dtype=float)
        out *= f
        out += a
    np.copyto(out, a, where=a == b)
    np.copyto(out, b, where=f >= 1.0)
    return out


def _make(t: Array, v: Array, a: Array, b: Array, tail: float | None, phantom: int = 0) -> Signal:
    """Build a signal, dropping breakpoints that rounding made non-increasing, and merging flat runs."""
    t = np.asarray(t, dtype=float)
    if t.shape[0] > 1 and not bool(np.all(t[1:] > t[:-1])):
        keep = np.ones(t.shape[0], dtype=bool)
        # keep the first of every run of non-increasing times; the segment after it keeps its right limit
        keep[1:] = t[1:] > np.maximum.accumulate(t)[:-1]
        idx = np.flatnonzero(keep)
        nxt = np.append(idx[1:], t.shape[0])  # segment k of the result spans original idx[k] .. nxt[k]
        a2 = a[idx[:-1]]
        b2 = b[nxt[:-1] - 1]
        t, v, a, b = t[idx], v[idx], a2, b2
    sig = Signal(t, np.asarray(v, dtype=float), np.asarray(a, float), np.asarray(b, float), tail)
    return _compact(sig, phantom=phantom)


def _compact(s: Signal, passes: int = 3, phantom: int = 0) -> Signal:
    """Remove interior breakpoints that carry no information: the signal is continuous there and the two
    adjacent pieces lie on one line — constant runs exactly (any length), sloped ones up to rounding
    (8 ulps) and only where neither neighbour goes in the same pass (collinearity within a tolerance is not
    transitive, so a chain is thinned one point at a time; at most ``passes`` rounds).

    Resampling onto a union grid and window shifts create many such points; dropping them keeps nested
    operators at O(n) breakpoints. A breakpoint that is a real kink or jump is never removed.

    ``phantom``: the number of flat infinite interior points that a caller left out of ``s`` (see
    :func:`_sup_window`). Such points are always dropped by the first pass and never decide another
    point's fate, so they only count in the first pass's decision whether to go on.
    """
    for _ in range(passes):
        m = len(s)
        if m < 3:
            return s
        v = s.v[1:-1]
        a0, b0, a1, b1 = s.a[:-1], s.b[:-1], s.a[1:], s.b[1:]
        with np.errstate(invalid="ignore", over="ignore"):
            cont = b0 == v
            cont &= a1 == v
            flat = a0 == v
            flat &= b1 == v
            flat &= cont
            # the collinearity test, only where it can matter (continuous, not flat, all three finite);
            # the same arithmetic as on the whole array: a0 + (b1 - a0) ((t1 - t0) / (t2 - t0))
            line = cont & ~flat
            line &= np.isfinite(v)
            line &= np.isfinite(a0)
            line &= np.isfinite(b1)
            idx = np.flatnonzero(line)
            if idx.shape[0] * 2 > line.shape[0]:
                t0, t1, t2 = s.t[:-2], s.t[1:-1], s.t[2:]
                pred = t1 - t0
                pred /= t2 - t0
                pred *= b1 - a0
                pred += a0
                pred -= v
                np.abs(pred, out=pred)
                tol = np.abs(a0)
                tol += np.abs(b1)
                tol += np.abs(v)
                tol *= 8 * np.finfo(float).eps
                line &= pred <= tol
            elif idx.shape[0]:
                ta, tb, tc = s.t[idx], s.t[idx + 1], s.t[idx + 2]
                ai, bi, vi = a0[idx], b1[idx], v[idx]
                pred = ai + (bi - ai) * ((tb - ta) / (tc - ta))
                tol = 8 * np.finfo(float).eps * (np.abs(ai) + np.abs(bi) + np.abs(vi))
                line[idx] = np.abs(pred - vi) <= tol
        cand = flat | line
        lonely = np.ones_like(line)
        lonely[1:] &= ~cand[:-1]
        lonely[:-1] &= ~cand[1:]
        drop = flat | (line & lonely)
        dropped = int(np.count_nonzero(drop))
        if dropped == 0:
            return s
        keep = np.ones(m, dtype=bool)
        keep[1:-1] = ~drop
        idx = np.flatnonzero(keep)
        # segment j of the result runs from idx[j] to idx[j+1]: the union of the pieces in between
        s = Signal(s.t[idx], s.v[idx], s.a[idx[:-1]], s.b[idx[1:] - 1], s.tail)
        if (dropped + phantom) * 64 < m + phantom:  # another pass would thin a few chains only
            return s
        phantom = 0
    return s


def from_samples(
    t: NDArray[np.float64], values: NDArray[np.float64], tail: float | None = None, *, own: bool = False
) -> Signal:
    """The continuous signal that interpolates ``values`` linearly in time between samples ``t``.

    The one-sided limits are read-only views of the values (a third of the memory of copies);
    ``values`` is copied first unless ``own`` says the signal may keep (and freeze) the caller's array.

    This is the convention for atom robustness (docs/semantics.md §1): computed at the samples, interpolated linearly.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.ndim != 1 or t.shape != v.shape or t.shape[0] < 1:
        raise ValueError(f"need matching 1-D arrays, got t {t.shape} and values {v.shape}")
    if not bool(np.all(t[1:] > t[:-1])):
        raise ValueError("sample times must be strictly increasing")
    if not own and v is values:
        v = v.copy()  # the caller keeps its array
    v.setflags(write=False)
    a = v[:-1]  # views: a continuous signal's one-sided limits are its sample values (read-only)
    b = v[1:]
    inf_seg = ~(np.isfinite(a) & np.isfinite(b))
    if bool(inf_seg.any()):
        # a segment touching an infinite sample is not linear; keep it infinite only where both ends agree
        same = inf_seg & (a == b)
        if not bool(np.all(same == inf_seg)):
            raise ValueError("a linear piece between a finite and an infinite sample is not representable")
    return Signal(t, v, a, b, tail)


def constant(t0: float, end: float, value: float, tail: float | None = None) -> Signal:
    """The constant signal ``value`` on ``[t0, end]``."""
    if end > t0:
        return Signal(
            np.array([t0, end]), np.array([value, value]), np.array([value]), np.array([value]), tail
        )
    return Signal(np.array([t0]), np.array([value]), np.empty(0), np.empty(0), tail)


def _limits_are_views(s: Signal) -> bool:
    """Whether ``s.a`` and ``s.b`` are the views ``s.v[:-1]`` and ``s.v[1:]`` (a continuous signal made by
    :func:`from_samples`)."""
    v, a, b = s.v, s.a, s.b
    if v.shape[0] < 2 or a.base is None or b.base is None or a.base is not b.base:
        return False
    step = v.strides[0]
    start = v.__array_interface__["data"][0]
    return (
        a.strides[0] == step
        and b.strides[0] == step
        and a.__array_interface__["data"][0] == start
        and b.__array_interface__["data"][0] == start + step
        and (v.base is a.base or v is a.base)
    )


def negate(s: Signal) -> Signal:
    """``ρ(¬φ) = −ρ(φ)`` (Fainekos–Pappas). A continuous signal whose limits are views of its values
    (:func:`from_samples`) keeps that form: one negated array instead of three, the same floats."""
    tail = None if s.tail is None else -s.tail
    if _limits_are_views(s):
        v = np.negative(s.v)
        return Signal(s.t, v, v[:-1], v[1:], tail)
    return Signal(s.t, -s.v, -s.a, -s.b, tail)


# ------------------------------------------------------------------------------------------------ resampling


#: Grid points per block of the elementwise resampling loops: their temporaries stay a few MB.
_BLOCK = 1 << 16


def _resample(
    s: Signal, u: Array, k: NDArray[np.intp] | None = None, on: NDArray[np.bool_] | None = None
) -> tuple[Array, Array, Array]:
    """Point values and segment limits of ``s`` on a finer grid ``u`` (``u`` ⊇ ``s.t``, same ends).

    ``k`` / ``on``: ``searchsorted(s.t, u, "right") - 1`` and ``s.t[k] == u`` when the caller has them.
    Computed block by block into the three results (every value depends on its own grid point and the
    next one only): the same floats as on the whole grid at once, without its temporaries.
    """
    if u.shape == s.t.shape and bool(np.array_equal(u, s.t)):
        return s.v, s.a, s.b
    if k is None or on is None:
        k = np.searchsorted(s.t, u, side="right") - 1
        on = s.t[k] == u
    m = len(s)
    n = u.shape[0]
    v = np.empty(n)
    a = np.empty(n - 1)
    b = np.empty(n - 1)
    for lo in range(0, n, _BLOCK):
        hi = min(n, lo + _BLOCK)
        kb = k[lo:hi]
        ks = np.minimum(kb, m - 2)
        t_lo = s.t[ks]
        h = s.t[ks + 1] - t_lo
        frac = (u[lo:hi] - t_lo) / h
        sa, sb = s.a[ks], s.b[ks]
        line = _lin(sa, sb, frac)
        # sub-segment j = (u[j], u[j+1]) lies inside segment k[j] of s: its start is the point value's line
        e = min(hi, n - 1) - lo  # the segments that start in this block
        a[lo : lo + e] = line[:e]
        b[lo : lo + e] = _lin(sa[:e], sb[:e], (u[lo + 1 : lo + 1 + e] - t_lo[:e]) / h[:e])
        np.copyto(line, s.v[kb], where=on[lo:hi])
        v[lo:hi] = line
    return v, a, b


@dataclass(frozen=True, slots=True)
class _Pair:
    """Two signals on one grid with every crossing of their linear pieces inserted as a breakpoint.

    ``cut`` holds the indices of the original segments that received a crossing point.
    """

    t: Array
    fv: Array
    fa: Array
    fb: Array
    gv: Array
    ga: Array
    gb: Array
    cut: NDArray[np.intp]


def _cross(u: Array, fv: Array, fa: Array, fb: Array, gv: Array, ga: Array, gb: Array) -> _Pair:
    """Insert the crossing point of ``f`` and ``g`` on every segment where they cross (DFM 2013, §3)."""
    return _cross_owned([u, fv, fa, fb, gv, ga, gb])


def _cross_owned(cols: list[Array]) -> _Pair:
    """:func:`_cross` of ``cols = [u, fv, fa, fb, gv, ga, gb]``; each array is replaced in the list by its
    copy with the crossings as soon as that copy is made, so when the list holds the only reference to
    an input it is freed then (one extra array in memory at a time, not seven)."""
    none = np.empty(0, dtype=np.intp)
    u, fv, fa, fb, gv, ga, gb = cols
    if u.shape[0] < 2:
        return _Pair(u, fv, fa, fb, gv, ga, gb, none)
    with np.errstate(invalid="ignore", over="ignore"):
        da = fa - ga
        db = fb - gb
        cross = ((da < 0) & (db > 0)) | ((da > 0) & (db < 0))
    if not bool(cross.any()):
        return _Pair(u, fv, fa, fb, gv, ga, gb, none)
    j = np.flatnonzero(cross)
    del cross
    # a crossing needs two finite linear pieces: an infinite piece is constant and cannot cross inside
    j = j[np.isfinite(da[j]) & np.isfinite(db[j])]
    lam = da[j] / (da[j] - db[j])
    del da, db
    c = u[j] + (u[j + 1] - u[j]) * lam
    ok = (c > u[j]) & (c < u[j + 1])
    j, lam, c = j[ok], lam[ok], c[ok]
    fc = _lin(fa[j], fb[j], lam)
    gc = _lin(ga[j], gb[j], lam)
    del u, fv, fa, fb, gv, ga, gb
    vals = [c, fc, fc, fc, gc, gc, gc]
    # np.insert(·, j + 1, ·) on the points and segment starts, np.insert(·, j, ·) on the segment ends
    ends = (False, False, False, True, False, False, True)
    if j.shape[0] <= 64:
        # a few crossings: copy the runs between them (memcpy speed)
        cuts_pt = (j + 1).tolist()
        cuts_end = j.tolist()

        def put(old: Array, val: Array, cuts: list[int]) -> Array:
            parts = []
            prev = 0
            for r, k in enumerate(cuts):
                parts.append(old[prev:k])
                parts.append(val[r : r + 1])
                prev = k
            parts.append(old[prev:])
            return np.concatenate(parts)

        for i in range(7):
            cols[i] = put(cols[i], vals[i], cuts_end if ends[i] else cuts_pt)
        return _Pair(cols[0], cols[1], cols[2], cols[3], cols[4], cols[5], cols[6], j)
    # many: the target slots found once; the r-th crossing lands at j[r] + 1 + r (points), j[r] + r (ends)
    r = np.arange(j.shape[0])
    m = cols[0].shape[0]
    new_pt = np.zeros(m + j.shape[0], dtype=bool)
    new_pt[j + 1 + r] = True
    new_end = np.zeros(m - 1 + j.shape[0], dtype=bool)
    new_end[j + r] = True
    new_start = new_pt[:-1]  # segment k starts at point k: the same slots
    del r

    def put_mask(old: Array, val: Array, slot: NDArray[np.bool_]) -> Array:
        out = np.empty(slot.shape[0], dtype=np.result_type(old, val))
        out[slot] = val
        out[~slot] = old
        return out

    for i in range(7):
        slot = new_end if ends[i] else (new_pt if i in (0, 1, 4) else new_start)
        cols[i] = put_mask(cols[i], vals[i], slot)
    return _Pair(cols[0], cols[1], cols[2], cols[3], cols[4], cols[5], cols[6], j)


def _pair(f: Signal, g: Signal) -> _Pair:
    """Resample ``f`` and ``g`` onto a common grid and insert their crossing points (DFM 2013, §3)."""
    if f.t.shape == g.t.shape and bool(np.array_equal(f.t, g.t)):
        u = f.t
        return _cross(u, f.v, f.a, f.b, g.v, g.a, g.b)
    if f.t[0] != g.t[0] or f.t[-1] != g.t[-1]:
        raise ValueError(f"signals on different domains [{f.start}, {f.end}] and [{g.start}, {g.end}]")
    # the union grid and both signals' positions on it from one binary search (= _grid + searches)
    u, kf, on_f, kg, on_g = _window_grid(f.t, g.t)
    cols = [u, *_resample(f, u, kf, on_f)]
    del kf, on_f
    cols += _resample(g, u, kg, on_g)
    del u, kg, on_g
    return _cross_owned(cols)  # the only references to the resampled arrays: freed as they are copied


def _tail2(f: Signal, g: Signal, op: Callable[[float, float], float]) -> float | None:
    if (f.tail is None) != (g.tail is None):
        raise ValueError("cannot combine a completed signal with a truncated one")
    return None if f.tail is None or g.tail is None else op(f.tail, g.tail)


def minimum(f: Signal, g: Signal) -> Signal:
    """Pointwise ``min`` (conjunction), exact: crossings become breakpoints."""
    p = _pair(f, g)
    return _make(
        p.t, np.minimum(p.fv, p.gv), np.minimum(p.fa, p.ga), np.minimum(p.fb, p.gb), _tail2(f, g, min)
    )


def maximum(f: Signal, g: Signal) -> Signal:
    """Pointwise ``max`` (disjunction), exact: crossings become breakpoints."""
    p = _pair(f, g)
    return _make(
        p.t, np.maximum(p.fv, p.gv), np.maximum(p.fa, p.ga), np.maximum(p.fb, p.gb), _tail2(f, g, max)
    )


# ------------------------------------------------------------------------------------------------ time shift


def shift(s: Signal, d: float, fill: float) -> Signal:
    """``z(t) = s(t + d)`` on ``[t0, T]``, with ``z = fill`` where ``t + d > T``; ``d >= 0``."""
    if d == 0:
        return s
    t0, end = s.start, s.end
    lo = t0 + d
    if lo > end:
        return constant(t0, end, fill, s.tail)
    # cut s at lo: the first kept breakpoint is lo itself
    k = int(np.searchsorted(s.t, lo, side="right")) - 1
    if s.t[k] == lo:
        t = s.t[k:] - d
        v, a, b = s.v[k:], s.a[k:], s.b[k:]
    else:
        frac = (lo - s.t[k]) / (s.t[k + 1] - s.t[k])
        mid = float(_lin(s.a[k], s.b[k], frac))
        t = np.concatenate(([lo], s.t[k + 1 :])) - d
        v = np.concatenate(([mid], s.v[k + 1 :]))
        a = np.concatenate(([mid], s.a[k + 1 :]))
        b = s.b[k:]
    t = t.copy()
    t[0] = t0
    # the shifted end T - d is followed by the fill on (T - d, T]
    if t[-1] < end:
        t = np.append(t, end)
        v = np.append(v, fill)
        a = np.append(a, fill)
        b = np.append(b, fill)
    else:  # rounding made T - d == T: nothing to fill
        t[-1] = end
    return _make(t, v, a, b, s.tail)


# ------------------------------------------------------------------------------------------------ windows


def _range_max(values: Array, lo: NDArray[np.intp], hi: NDArray[np.intp]) -> Array:
    """``max(values[lo[i]:hi[i]])`` for every query (``-inf`` when empty), vectorised.

    A sparse table built one level at a time (doubling): level ``j`` holds the maxima of blocks of
    ``2**j``; a query of length ``L`` is the max of two overlapping blocks of level ``floor(log2 L)``.
    O(n log w) work in numpy for windows of at most ``w`` samples and O(n) memory. It computes the same
    sliding maxima as Lemire's wedge (tested equal to it in ``tests/test_signal.py``), without a Python
    loop per sample.
    """
    return _range_max_multi(values, [np.asarray(lo, dtype=np.intp)], [np.asarray(hi, dtype=np.intp)])[0]


def _range_max_multi(
    values: Array, los: Sequence[NDArray[np.intp]], his: Sequence[NDArray[np.intp]]
) -> list[Array]:
    """:func:`_range_max` of several query sets on one table (built once). A query of length ``L`` is
    answered on level ``floor(log2 L)`` as the table is built; the levels are kept as one byte per query
    and the answers gathered block by block, so the memory beside the results is a few blocks."""
    values = np.asarray(values, dtype=float)
    outs: list[Array] = []
    levels: list[NDArray[np.int8]] = []
    top = -1
    for lo, hi in zip(los, his, strict=True):
        outs.append(np.full(lo.shape, -_INF))
        level = np.empty(lo.shape, dtype=np.int8)
        for start in range(0, lo.shape[0], _BLOCK):
            sl = slice(start, start + _BLOCK)
            length = hi[sl] - lo[sl]
            # floor(log2 L) exactly: frexp gives L = m 2^e with m in [0.5, 1); -1 for an empty window
            lv = np.frexp(length.astype(float))[1] - 1
            lv[length <= 0] = -1
            level[sl] = lv
        levels.append(level)
        if level.size:
            top = max(top, int(level.max()))
    table = values
    for j in range(top + 1):
        if j:
            w = 1 << (j - 1)
            table = np.maximum(table[:-w], table[w:])
        span = 1 << j
        for lo, hi, out, level in zip(los, his, outs, levels, strict=True):
            for start in range(0, lo.shape[0], _BLOCK):
                sl = slice(start, start + _BLOCK)
                pick = level[sl] == j
                if pick.any():
                    view = out[sl]
                    view[pick] = np.maximum(table[lo[sl][pick]], table[hi[sl][pick] - span])
    return outs


def _limits(s: Signal, fill: float) -> tuple[Array, Array]:
    """Left limits ``L`` (``-inf`` at t0) and right limits ``R`` (``fill`` at T) at every breakpoint."""
    left = np.concatenate(([-_INF], s.b))
    right = np.concatenate((s.a, [fill]))
    return left, right


def _thin_plus_inf(s: Signal) -> Signal | None:
    """``s`` without the interior points of its ``+inf`` runs (``+inf`` there and on both sides), or None
    when there are few."""
    m = len(s)
    if m < 3:
        return None
    with np.errstate(invalid="ignore"):
        inner = (s.v[1:-1] == _INF) & (s.b[:-1] == _INF) & (s.a[1:] == _INF)
    count = int(np.count_nonzero(inner))
    if count * 8 < m:
        return None
    keep = np.ones(m, dtype=bool)
    keep[1:-1] = ~inner
    idx = np.flatnonzero(keep)
    # the pieces between two kept points are +inf: the merged piece is +inf
    return Signal(s.t[idx], s.v[idx], s.a[idx[:-1]], s.b[idx[1:] - 1], s.tail)


def _grid_size(t: Array, sk: Array) -> int:
    """``len`` of the event grid of :func:`_window_grid` (the distinct values of ``t`` and ``sk > t[0]``)."""
    n = t.shape[0]
    y = sk[int(np.searchsorted(sk, t[0], side="right")) :]
    p = np.searchsorted(t, y, side="left")
    fresh = t[np.minimum(p, n - 1)] != y
    fresh |= p >= n
    if y.shape[0] > 1:
        fresh[1:] &= y[1:] != y[:-1]
    result: int = n + int(np.count_nonzero(fresh))
    return result


def _sup_window(s: Signal, lo_closed: bool, width: float, hi_closed: bool, thin: bool = True) -> Signal:
    """``z(t) = sup { s(t') : t' ∈ t + <0, width> }``, exact for PL signals with jumps.

    DFM 2013's decomposition, extended to one-sided limits: the sup over ``<p, q>`` is the max of the
    value at ``p`` (if closed) and ``s(p+)``, the value at ``q`` (if closed) and ``s(q-)``, and the
    peaks ``max(s(t_k-), s(t_k), s(t_k+))`` of the breakpoints strictly inside ``(p, q)`` — a sliding
    maximum over monotone index windows (:func:`_range_max`). The part of the window after ``T``
    contributes the tail (nothing when it is unknown).

    ``thin``: a bounded window first drops the interior points of the ``+inf`` runs of ``s`` (a negated
    task atom under ``G`` is ``+inf`` outside its activity). Every grid point they bring has ``+inf`` on
    both sides in the result, so the exact result loses only flat ``+inf`` points, which the compaction
    drops anyway; they are passed to it as phantoms, and the result is the same signal, bit for bit, as
    without thinning (tested).
    """
    grid_total = None
    if thin and not math.isinf(width):
        thinned = _thin_plus_inf(s)
        if thinned is not None:
            grid_total = _grid_size(s.t, s.t - width)
            s = thinned
    fill = -_INF if s.tail is None else s.tail
    left, right = _limits(s, fill)
    peaks = np.maximum(np.maximum(left, right), s.v)
    if math.isinf(width):
        # value at the lower end p = t, then the peaks of every later breakpoint and the tail
        e_lo = Signal(s.t, np.maximum(s.v, right) if lo_closed else right, s.a, s.b, s.tail)
        suf = np.maximum.accumulate(peaks[::-1])[::-1]
        inner = np.append(suf[1:], -_INF)
        inner = np.maximum(inner, fill)
        seg = inner[:-1]
        return maximum(e_lo, Signal(s.t, inner, seg, seg, s.tail))
    # everything below lives on the event grid g: breakpoints t_k (leave the window) and
    # t_k - width (enter it); it holds the breakpoints of e_lo (t) and of e_hi (t - width) as well
    sk = s.t - width
    g, kt, on_t, ks, on_s = _window_grid(s.t, sk)
    n = g.shape[0]
    # breakpoints strictly inside (g, g + width): a sliding maximum over monotone index windows
    lo_pt = kt + 1
    hi_pt = ks + 1 - on_s
    in_v, in_s = _range_max_multi(peaks, (lo_pt, lo_pt[:-1]), (hi_pt, ks[:-1] + 1))
    del lo_pt, hi_pt, peaks
    # e_lo(g) = value at the lower end: y(g) (closed: max with y(g+)), y(g+) (open)
    lo_pts = np.maximum(s.v, right) if lo_closed else right
    lo = _on_grid(s.t, lo_pts, s.a, s.b, g, kt, on_t, fill)
    del lo_pts, kt, on_t, right
    # e_hi(g) = value at the upper end q = g + width: y(q) (closed: max with y(q-)), y(q-) (open)
    hi_pts = np.maximum(s.v, left) if hi_closed else left
    hi = _on_grid(sk, hi_pts, s.a, s.b, g, ks, on_s, fill)
    del hi_pts, ks, on_s, left, sk
    # the arrays are handed over (each freed once its copy with the crossings exists)
    cols = [g, *lo, *hi]
    del g, lo, hi
    p = _cross_owned(cols)
    del cols
    t, cut = p.t, p.cut
    v1, a1, b1 = np.maximum(p.fv, p.gv), np.maximum(p.fa, p.ga), np.maximum(p.fb, p.gb)
    del p
    # the inner maximum is constant on every open segment of g, also at the crossings inserted there
    seg = np.repeat(in_s, 1 + np.bincount(cut, minlength=n - 1)) if cut.size else in_s
    pts = np.insert(in_v, cut + 1, in_s[cut]) if cut.size else in_v
    cols = [t, v1, a1, b1, pts, seg, seg]
    del t, v1, a1, b1, pts, seg, in_v, in_s
    q = _cross_owned(cols)
    del cols
    t, fv, fa, fb, gv, ga, gb = q.t, q.fv, q.fa, q.fb, q.gv, q.ga, q.gb
    del q
    v = np.maximum(fv, gv)
    del fv, gv
    a = np.maximum(fa, ga)
    del fa, ga
    b = np.maximum(fb, gb)
    del fb, gb
    phantom = 0 if grid_total is None else grid_total - n
    return _make(t, v, a, b, s.tail, phantom)


def _sup_window_start(s: Signal, lo_closed: bool, width: float, hi_closed: bool) -> float:
    """``_sup_window(s, lo_closed, width, hi_closed).v[0]`` for a finite ``width``, the same float, without
    the window signal: the lower end's value at ``t0``, the upper end's at ``t0 + width`` (found on the
    shifted breakpoints ``t - width`` as the event grid finds it) and the sliding maximum of the peaks
    strictly inside, one query of :func:`_range_max` (the same blocks on a slice of the peaks)."""
    m = len(s)
    if m < 3 or math.isinf(width):
        return float(_sup_window(s, lo_closed, width, hi_closed).v[0])
    fill = -_INF if s.tail is None else s.tail
    t0 = s.t[:1]
    sk = s.t - width
    k = int(np.searchsorted(sk, s.t[0], side="right")) - 1  # the last shifted breakpoint <= t0
    on = bool(sk[k] == s.t[0])
    # e_lo at t0: y(t0) (closed: max with y(t0+)), y(t0+)
    lo_v = np.maximum(s.v[:1], s.a[:1]) if lo_closed else s.a[:1]
    # e_hi at t0: the value at q = t0 + width as _on_grid gives it on the grid point t0 of the shifted signal
    if on:
        left_k = np.array([-_INF]) if k == 0 else s.b[k - 1 : k]
        hi_v = np.maximum(s.v[k : k + 1], left_k) if hi_closed else left_k
    elif k <= m - 2:
        t_lo = sk[k : k + 1]
        h = sk[k + 1 : k + 2] - t_lo
        hi_v = _lin(s.a[k : k + 1], s.b[k : k + 1], np.clip((t0 - t_lo) / h, 0.0, 1.0))
    else:
        hi_v = np.array([fill])
    # the peaks of the breakpoints 1 .. hi-1, strictly inside (t0, t0 + width)
    hi = k + 1 - int(on)
    if hi > 1:
        right = s.a[1:hi] if hi <= m - 1 else np.append(s.a[1:], fill)
        peaks = np.maximum(np.maximum(s.b[: hi - 1], right), s.v[1:hi])
        in_v = _range_max(peaks, np.zeros(1, dtype=np.intp), np.array([hi - 1], dtype=np.intp))
    else:
        in_v = np.array([-_INF])
    return float(np.maximum(np.maximum(lo_v, hi_v), in_v)[0])


def _window_grid(
    t: Array, sk: Array
) -> tuple[Array, NDArray[np.intp], NDArray[np.bool_], NDArray[np.intp], NDArray[np.bool_]]:
    """The event grid of a window: ``g`` = the sorted union of ``t`` and of ``sk = t - width`` after ``t[0]``.

    Also returns ``kt = searchsorted(t, g, "right") - 1``, ``on_t = t[kt] == g``,
    ``ks = searchsorted(sk, g, "right") - 1`` and ``on_s = sk[ks] == g``. Computed from one binary search
    of ``sk`` in ``t`` (``t`` strictly increasing, ``sk`` non-decreasing and ``sk[0] <= t[0]``): a new
    grid point ``sk[j]`` lands after the ``p_j`` times ``t < sk[j]`` and ``t_i`` after the new points with
    ``p <= i``. Equal to the merge and two searches (tested equal in ``tests/test_signal.py``).
    """
    n = t.shape[0]
    j0 = int(np.searchsorted(sk, t[0], side="right"))  # sk[:j0] <= t0 < sk[j0:]
    y = sk[j0:]
    p = np.searchsorted(t, y, side="left")  # t[p-1] < y <= t[p]
    hit = t[np.minimum(p, n - 1)] == y
    hit &= p < n
    if y.shape[0] > 1 and not bool(np.all(y[1:] > y[:-1])):
        # rounding made some sk equal: a run of equal values is one grid point, found by its last index
        first = np.flatnonzero(np.concatenate(([True], y[1:] != y[:-1])))
        last = np.append(first[1:], y.shape[0]) - 1
        keep = ~hit[first]
        fresh, ks_y = first[keep], j0 + last[keep]
    else:
        fresh = np.flatnonzero(~hit)
        ks_y = j0 + fresh
    yk, pk = y[fresh], p[fresh]
    nk = yk.shape[0]
    ar = np.arange(n)
    pos_t = ar + np.cumsum(np.bincount(pk, minlength=n + 1)[:n])
    pos_y = pk + np.arange(nk)
    total = n + nk
    g = np.empty(total)
    g[pos_t] = t
    g[pos_y] = yk
    kt = np.empty(total, dtype=np.intp)
    kt[pos_t] = ar
    kt[pos_y] = pk - 1
    on_t = np.zeros(total, dtype=bool)
    on_t[pos_t] = True
    # sk <= t_i: the j0 values <= t0 and every y with p <= i (duplicates included)
    ks_t = j0 - 1 + np.cumsum(np.bincount(p, minlength=n + 1)[:n])
    ks = np.empty(total, dtype=np.intp)
    ks[pos_t] = ks_t
    ks[pos_y] = ks_y
    on_s = np.ones(total, dtype=bool)
    on_s[pos_t] = sk[ks_t] == t
    return g, kt, on_t, ks, on_s


def _on_grid(
    tk: Array,
    pts: Array,
    a: Array,
    b: Array,
    g: Array,
    k: NDArray[np.intp],
    on: NDArray[np.bool_],
    fill: float,
) -> tuple[Array, Array, Array]:
    """Values of the signal (breakpoints ``tk``, point values ``pts``, limits ``a``, ``b``) on grid ``g``.

    ``k[i]`` is the last breakpoint ``<= g[i]`` and ``on[i]`` whether it equals ``g[i]``; beyond the last
    breakpoint (``k = m - 1`` and not on it) the value is ``fill``. Every breakpoint of the signal that
    lies in ``[g[0], g[-1]]`` must be in ``g``.
    """
    m = tk.shape[0]
    n = g.shape[0]
    v = np.empty(n)
    sa = np.empty(n - 1)
    sb = np.empty(n - 1)
    for lo in range(0, n, _BLOCK):  # block by block: every value depends on its grid point and the next
        hi = min(n, lo + _BLOCK)
        e = min(hi, n - 1) - lo  # the segments that start in this block
        kb = k[lo:hi]
        inside = kb <= m - 2
        ki = np.minimum(kb, m - 2)
        t_lo = tk[ki]
        h = tk[ki + 1] - t_lo
        frac = np.clip((g[lo:hi] - t_lo) / h, 0.0, 1.0)
        ak, bk = a[ki], b[ki]
        line = _lin(ak, bk, frac)
        outside = ~inside[:e]
        sa_b = line[:e].copy()
        np.copyto(sa_b, fill, where=outside)
        sb_b = _lin(ak[:e], bk[:e], np.clip((g[lo + 1 : lo + 1 + e] - t_lo[:e]) / h[:e], 0.0, 1.0))
        np.copyto(sb_b, fill, where=outside)
        np.copyto(line, fill, where=~inside)
        np.copyto(line, pts[kb], where=on[lo:hi])
        v[lo:hi] = line
        sa[lo : lo + e] = sa_b
        sb[lo : lo + e] = sb_b
    return v, sa, sb


def _one_sided(s: Signal, x: float, right: bool) -> float:
    """``s(x+)`` (``right``) or ``s(x-)`` for ``x`` inside the domain (at ``T`` the right limit is the tail)."""
    k = int(np.searchsorted(s.t, x, side="right")) - 1
    if s.t[k] == x:
        if right:
            if k == len(s) - 1:
                return -_INF if s.tail is None else float(s.tail)
            return float(s.a[k])
        return float(s.b[k - 1]) if k > 0 else -_INF
    return float(_lin(s.a[k], s.b[k], (x - s.t[k]) / (s.t[k + 1] - s.t[k])))


def window_value(
    s: Signal, t: float, lo: float, hi: float, lo_closed: bool = True, hi_closed: bool = True
) -> float:
    """``sup { s(t') : t' ∈ t + <lo, hi> }`` at one time ``t``, exact (the one-window case of :func:`eventually`).

    The window after T contributes the tail; with an unknown tail it is truncated to the trace and an
    empty window gives ``-inf``. O(n) without building a signal, for a formula's value at its root.
    """
    fill = -_INF if s.tail is None else float(s.tail)
    end = s.end
    p, q = t + lo, t + hi
    if p > end or (p == end and not lo_closed):
        return fill
    vals = [_one_sided(s, p, right=True)]
    if lo_closed:
        vals.append(s.at(p))
    if q > end:
        vals += [float(s.v[-1]), fill]
        if p < end:
            vals.append(_one_sided(s, end, right=False))
        q_in = end
    else:
        vals.append(_one_sided(s, q, right=False))
        if hi_closed:
            vals.append(s.at(q))
        q_in = q
    i = int(np.searchsorted(s.t, p, side="right"))
    j = int(np.searchsorted(s.t, q_in, side="left"))
    if j > i:
        vals.append(float(s.v[i:j].max()))
        vals.append(float(s.b[i - 1 : j - 1].max()) if i >= 1 else float(s.b[: j - 1].max(initial=-_INF)))
        vals.append(float(s.a[i:j].max()))
    return max(vals)


def eventually(s: Signal, lo: float, hi: float, lo_closed: bool = True, hi_closed: bool = True) -> Signal:
    """``ρ(◇_<lo,hi> φ)(t) = sup_{t' ∈ t + <lo, hi>} ρ(φ)(t')`` (Fainekos–Pappas; DFM 2013 windows).

    Computed as ``◇_<0, hi-lo>`` followed by a shift by ``lo``. With an unknown tail the window is
    truncated to the trace (an empty window gives ``-inf``).
    """
    fill = -_INF if s.tail is None else s.tail
    z = _sup_window(s, lo_closed, hi - lo, hi_closed)
    return shift(z, lo, fill)


def always(s: Signal, lo: float, hi: float, lo_closed: bool = True, hi_closed: bool = True) -> Signal:
    """``ρ(□_I φ) = −ρ(◇_I ¬φ)``: the inf over the window (``+inf`` when the truncated window is empty)."""
    return negate(eventually(negate(s), lo, hi, lo_closed, hi_closed))


def _clip_scan(lo: Array, hi: Array, z0: float, width: int | None = None) -> Array:
    """Outputs of ``z_i = min(hi_i, max(lo_i, z_{i-1}))`` for i = 0..n-1 from ``z_{-1} = z0``, vectorised.

    Each step is the clamp ``clip(·, lo_i, hi_i)`` (normalised so ``lo <= hi``); clamps compose
    associatively (``clip(clip(z, l1, h1), l2, h2) = clip(z, clip(l1, l2, h2), clip(h1, l2, h2))``). A
    two-level scan: blocks of ``B ≈ √n`` steps (``width``, when given) are composed column by column
    (vectorised across blocks), the block totals are chained, and every prefix is applied to its block's
    input: O(n) numpy work and O(√n) Python steps.
    """
    n = lo.shape[0]
    if n == 0:
        empty: Array = np.minimum(lo, hi)
        return empty
    width = max(1, int(math.isqrt(n))) if width is None else width
    L, H = _compose_blocks(lo, hi, width)
    z_in, _ = _chain(L[-1], H[-1], z0)
    out = np.minimum(H, np.maximum(L, np.array(z_in, dtype=float)[None, :]))
    scan: Array = out.T.reshape(-1)[:n]
    return scan


def _compose_blocks(lo: Array, hi: Array, width: int) -> tuple[Array, Array]:
    """The prefix compositions of the clamps of every block of ``width`` steps: row c of ``L``, ``H`` (shape
    ``(width, blocks)``) is the composition of steps 0..c of each block (identity clamps pad the last)."""
    lo = np.minimum(lo, hi)
    n = lo.shape[0]
    nb = -(-n // width)
    pad = nb * width - n
    # column c of the blocks is row c here (contiguous)
    L = np.concatenate((lo, np.full(pad, -_INF))).reshape(nb, width).T.copy()
    H = np.concatenate((hi, np.full(pad, _INF))).reshape(nb, width).T.copy()
    t1 = np.empty(nb)
    t2 = np.empty(nb)
    for c in range(1, width):
        # compose clamp c after clamps 0..c-1: l = min(h_c, max(l_c, L)), h = min(h_c, max(l_c, H)), in place
        np.maximum(L[c], L[c - 1], out=t1)
        np.maximum(L[c], H[c - 1], out=t2)
        np.minimum(H[c], t1, out=L[c])
        np.minimum(H[c], t2, out=H[c])
    return L, H


def _chain(lows: Array, highs: Array, z: float) -> tuple[list[float], float]:
    """Block totals applied in turn from ``z``: every block's input, and the output of the last."""
    z_in = []
    for lt, ht in zip(lows.tolist(), highs.tolist(), strict=True):
        z_in.append(z)
        z = min(ht, max(lt, z))
    return z_in, z


@overload
def _until_untimed(phi: Signal, psi: Signal, strict: bool, start_only: Literal[False] = False) -> Signal: ...
@overload
def _until_untimed(phi: Signal, psi: Signal, strict: bool, start_only: Literal[True]) -> float: ...
def _until_untimed(phi: Signal, psi: Signal, strict: bool, start_only: bool = False) -> Signal | float:
    """``ρ(φ U ψ)(t) = sup_{t' ≥ t} min(ψ(t'), inf_{[t,t']} φ)`` (non-strict, Def. 3), exact.

    With ``strict`` the witness must lie strictly after ``t`` (``U_(0,∞)``), used for open lower bounds.
    After inserting the crossings of φ and ψ, on an open segment ``(t_k, t_{k+1})`` the value is
    ``min(φ(t), max(ψ(t), C_k))`` with the constant ``C_k = min(φ(t_{k+1}-), max(ψ(t_{k+1}-), z(t_{k+1})))``
    (split ``sup_{t'≥t}`` at ``t_{k+1}``; lattice distributivity), and at a breakpoint
    ``z(t_k) = min(φ(t_k), max(ψ(t_k), z(t_k+)))``. The backward pass is a chain of clamps
    (:func:`_clip_scan`). The trace end is initialised from the tail (no witness after T if unknown).
    ``start_only`` returns the value at ``t0`` only (the signal's ``v[0]``), without building the signal.
    """
    p = _pair(phi, psi)
    m = p.t.shape[0]
    if (phi.tail is None) != (psi.tail is None):
        raise ValueError("cannot combine a completed signal with a truncated one")
    z_tail = -_INF if phi.tail is None or psi.tail is None else min(phi.tail, psi.tail)
    # step sequence, applied from the end of the trace backwards:
    #   point m-1, then for k = m-2..0: segment end (b), segment start (a), point k (v)
    if start_only:
        return _until_start(p, m, z_tail, strict)
    los = [p.gv[m - 1 : m]]
    his = [p.fv[m - 1 : m]]
    if m > 1:
        rb = slice(None, None, -1)
        inter_lo = np.stack((p.gb[rb], p.ga[rb], p.gv[: m - 1][rb]), axis=1).reshape(-1)
        inter_hi = np.stack((p.fb[rb], p.fa[rb], p.fv[: m - 1][rb]), axis=1).reshape(-1)
        los.append(inter_lo)
        his.append(inter_hi)
    out = _clip_scan(np.concatenate(los), np.concatenate(his), z_tail)
    z_pt_rev = out[0::3]  # z at points m-1, m-2, ..., 0
    z_pt = z_pt_rev[::-1]
    if m > 1:
        c_rev = out[1::3]  # C_k for k = m-2..0
        zplus_rev = out[2::3]
        c = c_rev[::-1]
        zplus = np.append(zplus_rev[::-1], z_tail)
    else:
        c = np.empty(0)
        zplus = np.array([z_tail])
    if strict:
        z_pt = np.minimum(p.fv, zplus)
    tail = None if phi.tail is None else z_tail
    if m == 1:
        return Signal(p.t, z_pt, np.empty(0), np.empty(0), tail)
    phi_s = Signal(p.t, p.fv, p.fa, p.fb, tail)
    psi_s = Signal(p.t, p.gv, p.ga, p.gb, tail)
    c_s = Signal(p.t, np.full(m, -_INF), c, c.copy(), tail)
    z = minimum(phi_s, maximum(psi_s, c_s))
    # overwrite the point values at the grid points (crossings inserted inside segments are continuous)
    pos = np.searchsorted(z.t, p.t)
    present = (pos < len(z)) & (z.t[np.minimum(pos, len(z) - 1)] == p.t)
    v = z.v.copy()
    v[pos[present]] = z_pt[present]
    return _make(z.t, v, z.a, z.b, tail)


#: Segments per block of the start-only clamp chain (three steps each): about 4 MB of steps at a time.
_CHAIN_BLOCK = 1 << 16


def _until_start(p: _Pair, m: int, z_tail: float, strict: bool) -> float:
    """The value at ``t0`` of :func:`_until_untimed` (its ``start_only`` case) without the whole chain of
    clamps in memory: the same blocks as one :func:`_clip_scan` of it, composed a few thousand at a time
    from the end of the trace and chained, then the last blocks scanned — the same operations on the same
    floats, so the same value (signed zeros included)."""
    n = 1 + 3 * (m - 1)
    width = max(1, int(math.isqrt(n)))
    keep = 2 * width  # the last two outputs may lie in the last two blocks: scanned at the end
    los: list[Array] = [p.gv[m - 1 : m]]
    his: list[Array] = [p.fv[m - 1 : m]]
    held, done, z = 1, 0, z_tail
    for hi in range(m - 1, 0, -_CHAIN_BLOCK):
        lo = max(0, hi - _CHAIN_BLOCK)
        rb = slice(hi - 1, lo - 1 if lo > 0 else None, -1)  # k = hi-1 .. lo
        los.append(np.stack((p.gb[rb], p.ga[rb], p.gv[rb]), axis=1).reshape(-1))
        his.append(np.stack((p.fb[rb], p.fa[rb], p.fv[rb]), axis=1).reshape(-1))
        held += 3 * (hi - lo)
        whole = (held - keep) // width * width  # whole blocks that leave the last two unconsumed
        if whole > 0 and n - done - whole > keep:
            a, b = np.concatenate(los), np.concatenate(his)
            L, H = _compose_blocks(a[:whole], b[:whole], width)
            _, z = _chain(L[-1], H[-1], z)
            los, his = [a[whole:]], [b[whole:]]
            held -= whole
            done += whole
    out = _clip_scan(np.concatenate(los), np.concatenate(his), z, width)
    if not strict:
        return float(out[-1])
    zplus0 = out[-2:-1] if m > 1 else np.array([z_tail])
    return float(np.minimum(p.fv[:1], zplus0)[0])


def until(
    phi: Signal, psi: Signal, lo: float, hi: float, lo_closed: bool = True, hi_closed: bool = True
) -> Signal:
    """``ρ(φ U_<lo,hi> ψ)(t) = sup_{t' ∈ t+I} min(ψ(t'), inf_{[t,t']} φ)``, exact, every interval form.

    Donzé's rewrite for the non-strict Until, with the inf split at ``t + lo``:
    ``ρ = min(ρ(□_[0,lo] φ), shift_lo(min(ρ(◇_<0,hi-lo> ψ), ρ(φ U_<0,∞) ψ)))``, where ``U_(0,∞)``
    (open lower bound) asks for a witness strictly after the shifted origin. Valid because the inf of φ
    over ``[t, t']`` is non-increasing in ``t'`` (docs/semantics.md §6); for a closed lower bound this is
    ``◇_I ψ ∧ □_[0,lo](φ U ψ)``.
    """
    fill = -_INF if phi.tail is None else min(phi.tail, psi.tail if psi.tail is not None else -_INF)
    u = _until_untimed(phi, psi, strict=not lo_closed)
    if math.isinf(hi):
        core = u
    else:
        core = minimum(_sup_window(psi, lo_closed, hi - lo, hi_closed), u)
    shifted = shift(core, lo, fill)
    if lo == 0:
        return shifted
    return minimum(always(phi, 0.0, lo), shifted)


def until_start_value(
    phi: Signal, psi: Signal, hi: float, lo_closed: bool = True, hi_closed: bool = True
) -> float:
    """``until(phi, psi, 0, hi, lo_closed, hi_closed).at(phi.start)``, the same float, without building the
    Until signal: a root ``φ U_<0,hi> ψ`` only needs the clamp scan's value at ``t0`` and the window of ψ
    at ``t0`` (the point values at ``t0`` of ``min`` and of a zero shift are those of the operands)."""
    z0 = _until_untimed(phi, psi, strict=not lo_closed, start_only=True)
    if math.isinf(hi):
        return z0
    w0 = _sup_window_start(psi, lo_closed, hi, hi_closed)
    return float(np.minimum(np.array([w0]), np.array([z0]))[0])


# ------------------------------------------------------------------------------------------------ intervals

Piece = tuple[float, bool, float, bool]
"""An interval ``(lo, lo_closed, hi, hi_closed)``; ``lo == hi`` only when both ends are closed."""


def _nonempty(lo: float, lc: bool, hi: float, hc: bool) -> bool:
    return lo < hi or (lo == hi and lc and hc)


def _coalesce(pieces: Sequence[Piece]) -> tuple[Piece, ...]:
    """Sort and merge overlapping or touching intervals (``[a,b) ∪ [b,c] = [a,c]``, but not ``[a,b) ∪ (b,c]``)."""
    ps = sorted((p for p in pieces if _nonempty(*p)), key=lambda p: (p[0], not p[1]))
    out: list[Piece] = []
    for lo, lc, hi, hc in ps:
        if out:
            plo, plc, phi, phc = out[-1]
            if lo < phi or (lo == phi and (phc or lc)):
                if hi > phi or (hi == phi and hc):
                    out[-1] = (plo, plc, hi, hc if hi > phi else (hc or phc))
                continue
        out.append((lo, lc, hi, hc))
    return tuple(out)


@dataclass(frozen=True)
class IntervalSet:
    """A satisfaction signal: maximal disjoint intervals inside ``[t0, end]`` (Maler–Nickovic 2004).

    ``end`` is the trace end ``T`` (truncated semantics) or ``inf`` (a completed trace, whose part after
    ``T`` is constant). Build with :meth:`of`, which sorts, clips and coalesces.
    """

    pieces: tuple[Piece, ...]
    t0: float
    end: float

    @classmethod
    def of(cls, pieces: Sequence[Piece], t0: float, end: float) -> IntervalSet:
        """Clip ``pieces`` to ``[t0, end]`` (an end at ``inf`` stays open) and coalesce."""
        clipped: list[Piece] = []
        for lo, lc, hi, hc in pieces:
            if lo < t0:
                lo, lc = t0, True
            if hi > end:
                hi, hc = end, not math.isinf(end)
            if math.isinf(hi):
                hc = False
            clipped.append((lo, lc, hi, hc))
        return cls(_coalesce(clipped), t0, end)

    @classmethod
    def empty(cls, t0: float, end: float) -> IntervalSet:
        return cls((), t0, end)

    @classmethod
    def full(cls, t0: float, end: float) -> IntervalSet:
        return cls(((t0, True, end, not math.isinf(end)),), t0, end)

    def contains(self, s: float) -> bool:
        """Whether ``s`` belongs to the set."""
        for lo, lc, hi, hc in self.pieces:
            if (s > lo or (lc and s == lo)) and (s < hi or (hc and s == hi)):
                return True
        return False

    def complement(self) -> IntervalSet:
        """``¬φ``: the gaps in ``[t0, end]``, with the flags flipped."""
        out: list[Piece] = []
        cur, cur_closed = self.t0, True
        for lo, lc, hi, hc in self.pieces:
            out.append((cur, cur_closed, lo, not lc))
            cur, cur_closed = hi, not hc
        out.append((cur, cur_closed, self.end, not math.isinf(self.end)))
        return IntervalSet(tuple(p for p in out if _nonempty(*p)), self.t0, self.end)

    def intersect(self, other: IntervalSet) -> IntervalSet:
        """``φ ∧ ψ``: a two-pointer sweep; an end is closed iff the end that attains it is closed."""
        out: list[Piece] = []
        i = j = 0
        a, b = self.pieces, other.pieces
        while i < len(a) and j < len(b):
            lo1, lc1, hi1, hc1 = a[i]
            lo2, lc2, hi2, hc2 = b[j]
            if lo1 > lo2:
                lo, lc = lo1, lc1
            elif lo2 > lo1:
                lo, lc = lo2, lc2
            else:
                lo, lc = lo1, lc1 and lc2
            if hi1 < hi2:
                hi, hc = hi1, hc1
            elif hi2 < hi1:
                hi, hc = hi2, hc2
            else:
                hi, hc = hi1, hc1 and hc2
            if _nonempty(lo, lc, hi, hc):
                out.append((lo, lc, hi, hc))
            # advance the one that ends first (the open one on a tie)
            if hi1 < hi2 or (hi1 == hi2 and not hc1):
                i += 1
            else:
                j += 1
        return IntervalSet(_coalesce(out), self.t0, self.end)

    def union(self, other: IntervalSet) -> IntervalSet:
        """``φ ∨ ψ``: merge and coalesce to maximal intervals."""
        return IntervalSet(_coalesce(self.pieces + other.pieces), self.t0, self.end)

    def back_shift(self, lo: float, hi: float, lo_closed: bool, hi_closed: bool) -> IntervalSet:
        """``◇_<lo,hi> φ = ⋃ (I ⊖ <lo,hi>)`` with ``<m,n> ⊖ <a,b> = <m − b, n − a>``.

        The lower end is closed iff ``m`` and ``b`` are; the upper iff ``n`` and ``a`` are; clipped to the domain.
        """
        return IntervalSet.of(
            [_minus(p, lo, hi, lo_closed, hi_closed) for p in self.pieces], self.t0, self.end
        )

    def until(self, psi: IntervalSet, lo: float, hi: float, lo_closed: bool, hi_closed: bool) -> IntervalSet:
        """Non-strict ``φ U_<lo,hi> ψ = ⋃_{I ∈ φ, J ∈ ψ} I ∩ ((I ∩ J) ⊖ <lo,hi>)`` over maximal φ-intervals I."""
        out: list[Piece] = []
        j0 = 0
        jp = psi.pieces
        for piece in self.pieces:
            single = IntervalSet((piece,), self.t0, self.end)
            while j0 < len(jp) and (jp[j0][2] < piece[0]):
                j0 += 1
            j = j0
            while j < len(jp) and jp[j][0] <= piece[2]:
                k = single.intersect(IntervalSet((jp[j],), self.t0, self.end))
                for kp in k.pieces:
                    shifted = IntervalSet.of([_minus(kp, lo, hi, lo_closed, hi_closed)], self.t0, self.end)
                    out.extend(single.intersect(shifted).pieces)
                j += 1
        return IntervalSet(_coalesce(out), self.t0, self.end)


def _minus(p: Piece, a: float, b: float, ac: bool, bc: bool) -> Piece:
    m, mc, n, nc = p
    lo = m - b
    lc = mc and bc and not math.isinf(b)
    return (lo, lc, n - a, nc and ac)


def positive_set(s: Signal) -> IntervalSet:
    """``{t : s(t) >= 0}`` exactly: zero crossings are the roots of the linear pieces (not sampled).

    A known tail extends the set to ``[t0, ∞)`` (the completed trace); an unknown one stops it at ``T``.
    Vectorised: runs of wholly true slots (a point, or an open segment with both limits ``>= 0``) become
    intervals; a segment whose limits have strictly opposite signs adds the part on the true side of its root.
    """
    t, v, a, b = s.t, s.v, s.a, s.b
    m = t.shape[0]
    full = np.zeros(2 * m + 1, dtype=bool)  # padded: slot 2k+1 = point k, slot 2k+2 = segment k
    full[1::2] = v >= 0
    pieces: list[Piece] = []
    if m > 1:
        full[2:-1:2] = (a >= 0) & (b >= 0)
        cross = np.flatnonzero(((a > 0) & (b < 0)) | ((a < 0) & (b > 0)))
        if cross.size:
            t1, t2, ac, bc = t[cross], t[cross + 1], a[cross], b[cross]
            root = np.clip(t1 + (t2 - t1) * (ac / (ac - bc)), t1, t2)
            down = ac > 0
            for lo_, hi_, r, d in zip(t1.tolist(), t2.tolist(), root.tolist(), down.tolist(), strict=True):
                pieces.append((lo_, False, r, r < hi_) if d else (r, r > lo_, hi_, False))
    starts = np.flatnonzero(full[1:] & ~full[:-1])  # slot index (0-based: 2k point k, 2k+1 segment k)
    ends = np.flatnonzero(full[:-1] & ~full[1:]) - 1
    seg_start = starts % 2 == 1
    seg_end = ends % 2 == 1
    lo = t[starts // 2]
    hi = np.where(seg_end, t[np.minimum(ends // 2 + 1, m - 1)], t[ends // 2])
    pieces += zip(lo.tolist(), (~seg_start).tolist(), hi.tolist(), (~seg_end).tolist(), strict=True)
    end = s.end
    if s.tail is not None:
        end = _INF
        if s.tail >= 0:
            pieces.append((s.end, False, _INF, False))
    return IntervalSet(_coalesce(pieces), s.start, end)
