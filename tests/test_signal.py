"""Unit and property tests of mitlnav.check.signals: interval sets (Maler–Nickovic) and PL signals with jumps."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mitlnav.check import signals as sg
from mitlnav.check.signals import IntervalSet

INF = math.inf


# -- references: the slow, obvious versions the fast code is tested equal to ------------------------


def sliding_max_lemire(values: Sequence[float], lo: Sequence[int], hi: Sequence[int]) -> list[float]:
    """Lemire's streaming maximum over monotone windows ``values[lo[i]:hi[i]]`` (``-inf`` when empty).

    D. Lemire, "Streaming maximum-minimum filter using no more than three comparisons per element",
    Nordic J. Computing 13(4), 2006: a deque of indices with decreasing values; push pops dominated
    entries from the back, the front leaves when it falls out of the window. Both ``lo`` and ``hi`` must be
    non-decreasing. O(n + queries). The pure-Python reference for ``_range_max``.
    """
    wedge: deque[int] = deque()
    nxt = 0
    out: list[float] = []
    for i in range(len(lo)):
        while nxt < hi[i]:
            while wedge and values[wedge[-1]] <= values[nxt]:
                wedge.pop()
            wedge.append(nxt)
            nxt += 1
        while wedge and wedge[0] < lo[i]:
            wedge.popleft()
        out.append(float(values[wedge[0]]) if wedge and lo[i] < hi[i] else -INF)
    return out


def window_grid_reference(t: np.ndarray, sk: np.ndarray) -> tuple[np.ndarray, ...]:
    """``signals._window_grid`` by a merge and two binary searches over the grid (the reference)."""
    g = merge_reference(t, sk[sk > t[0]])
    kt = np.searchsorted(t, g, side="right") - 1
    ks = np.searchsorted(sk, g, side="right") - 1
    return g, kt, t[kt] == g, ks, sk[ks] == g


def merge_reference(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The sorted union of two sorted arrays (timsort merges the two runs in linear time)."""
    u = np.concatenate((x, y))
    u.sort(kind="stable")
    if u.shape[0] > 1:
        keep = np.empty(u.shape[0], dtype=bool)
        keep[0] = True
        np.not_equal(u[1:], u[:-1], out=keep[1:])
        u = u[keep]
    return u


def iset(*pieces: tuple[float, bool, float, bool], end: float = 10.0) -> IntervalSet:
    return IntervalSet.of(list(pieces), 0.0, end)


# ------------------------------------------------------------------------------------------------ interval sets


def test_union_coalesces_touching_intervals_only_when_the_point_is_covered() -> None:
    assert iset((1, True, 2, False), (2, True, 3, True)).pieces == ((1, True, 3, True),)
    assert iset((1, True, 2, True), (2, False, 3, True)).pieces == ((1, True, 3, True),)
    # [1,2) ∪ (2,3] keeps the gap point 2
    assert iset((1, True, 2, False), (2, False, 3, True)).pieces == ((1, True, 2, False), (2, False, 3, True))
    assert not iset((1, True, 2, False), (2, False, 3, True)).contains(2.0)


def test_degenerate_points_and_empty_pieces() -> None:
    s = iset((2, True, 2, True))
    assert s.contains(2.0) and not s.contains(2.0 + 1e-12)
    assert iset((2, True, 2, False)).pieces == ()  # [2, 2) is empty
    assert iset((3, False, 3, True)).pieces == ()


def test_complement_flips_flags_and_keeps_gap_points() -> None:
    s = iset((1, True, 2, False), (2, False, 3, True))
    c = s.complement()
    assert c.pieces == ((0, True, 1, False), (2, True, 2, True), (3, False, 10, True))
    assert c.complement().pieces == s.pieces
    assert IntervalSet.empty(0, 10).complement().pieces == ((0, True, 10, True),)
    assert IntervalSet.empty(0, INF).complement().pieces == ((0, True, INF, False),)


def test_intersection_end_flags() -> None:
    a = iset((1, True, 3, False))
    b = iset((3, True, 4, True), (0, True, 1, True))
    assert a.intersect(b).pieces == ((1, True, 1, True),)
    c = iset((2, False, 5, True))
    assert a.intersect(c).pieces == ((2, False, 3, False),)
    assert iset((1, True, 3, True)).intersect(iset((3, True, 5, True))).pieces == ((3, True, 3, True),)


def test_back_shift_flags() -> None:
    """<m,n> ⊖ <a,b> = <m-b, n-a>: lower closed iff m and b closed, upper iff n and a closed."""
    s = iset((5, True, 6, False))
    assert s.back_shift(1, 2, True, True).pieces == ((3, True, 5, False),)
    assert s.back_shift(1, 2, False, True).pieces == ((3, True, 5, False),)
    assert iset((5, True, 6, True)).back_shift(1, 2, False, False).pieces == ((3, False, 5, False),)
    # the degenerate point [5,5] shifted by [1,2] is [3,4]
    assert iset((5, True, 5, True)).back_shift(1, 2, True, True).pieces == ((3, True, 4, True),)
    # unbounded: everything before the interval's end (clipped to the domain start, closed)
    assert iset((5, True, 6, False)).back_shift(1, INF, True, False).pieces == ((0, True, 5, False),)


def test_until_rule_needs_maximal_phi_intervals() -> None:
    """φ U_[0,5] ψ over φ = [0,2) ∪ [2,4] (given un-coalesced, coalesced by of) and ψ = [3.5, 3.5]."""
    phi = iset((0, True, 2, False), (2, True, 4, True))
    psi = iset((3.5, True, 3.5, True))
    u = phi.until(psi, 0, 5, True, True)
    assert u.pieces == ((0, True, 3.5, True),)
    # with a gap point in φ the witness is out of reach from before the gap
    phi2 = iset((0, True, 2, False), (2, False, 4, True))
    assert phi2.until(psi, 0, 5, True, True).pieces == ((2, False, 3.5, True),)
    # open lower bound: the witness must be strictly later
    assert phi.until(psi, 0, 5, False, True).pieces == ((0, True, 3.5, False),)


def test_positive_set_solves_crossings_exactly_and_keeps_tangencies() -> None:
    s = sg.from_samples(np.array([0.0, 1.0, 2.0, 3.0]), np.array([-1.0, 1.0, 0.0, -2.0]))
    p = sg.positive_set(s)
    assert p.pieces == ((0.5, True, 2.0, True),)
    touch = sg.from_samples(np.array([0.0, 2.0, 4.0]), np.array([-1.0, 0.0, -1.0]))
    assert sg.positive_set(touch).pieces == ((2.0, True, 2.0, True),)
    # a known non-negative tail extends the set beyond T
    tail = sg.Signal(s.t, s.v, s.a, s.b, 1.0)
    assert sg.positive_set(tail).pieces == ((0.5, True, 2.0, True), (3.0, False, INF, False))


# ------------------------------------------------------------------------------------------------ signals


@given(
    vals=st.lists(st.floats(-5, 5, allow_nan=False), min_size=1, max_size=40),
    data=st.data(),
)
def test_range_max_equals_lemire(vals: list[float], data: st.DataObject) -> None:
    """The vectorised sparse-table sliding maximum equals Lemire's streaming wedge on monotone windows."""
    n = len(vals)
    k = data.draw(st.integers(1, 30))
    lo = sorted(data.draw(st.lists(st.integers(0, n), min_size=k, max_size=k)))
    width = data.draw(st.lists(st.integers(0, n), min_size=k, max_size=k))
    hi = np.maximum.accumulate(np.minimum(np.array(lo) + np.array(width), n)).tolist()
    got = sg._range_max(np.array(vals), np.array(lo), np.array(hi))
    assert got.tolist() == sliding_max_lemire(vals, lo, hi)
    for i in range(k):  # and the definition
        want = max(vals[lo[i] : hi[i]], default=-INF)
        assert got[i] == want


def test_minimum_inserts_the_crossing_exactly() -> None:
    t = np.array([0.0, 4.0])
    f = sg.from_samples(t, np.array([-1.0, 3.0]))
    g = sg.from_samples(t, np.array([1.0, -3.0]))
    m = sg.minimum(f, g)
    assert m.t.tolist() == [0.0, 1.0, 4.0]  # f = g = 0 at t = 1
    assert m.at(1.0) == 0.0 and m.at(0.0) == -1.0 and m.at(4.0) == -3.0
    assert m.at(0.5) == pytest.approx(-0.5) and m.at(2.5) == pytest.approx(-1.5)


def test_shift_fills_after_the_end() -> None:
    s = sg.from_samples(np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0, 4.0]))
    z = sg.shift(s, 0.5, -INF)
    assert z.at(0.0) == 1.0 and z.at(1.5) == 4.0 and z.at(1.75) == -INF and z.at(2.0) == -INF
    assert sg.shift(s, 3.0, 7.0).at(1.0) == 7.0


def test_compaction_keeps_kinks_and_jumps() -> None:
    """Collinear points go, kinks and jumps stay (the values are unchanged)."""
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    s = sg.Signal(t, np.array([0.0, 1.0, 2.0, 0.0, 5.0]), np.array([0.0, 1.0, 2.0, 0.0]),
                  np.array([1.0, 2.0, 0.0, 0.0]), None)  # fmt: skip
    c = sg._compact(s)
    assert c.t.tolist() == [0.0, 2.0, 3.0, 4.0]  # t=1 is on the line 0 -> 2; t=4 carries a jump (0 -> 5)
    for x in np.linspace(0, 4, 41):
        assert c.at(float(x)) == pytest.approx(s.at(float(x)), abs=1e-15)


def test_window_value_equals_the_window_signal() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        t = np.cumsum(np.concatenate(([0.0], rng.uniform(0.1, 1, 12))))
        s = sg.from_samples(t, rng.normal(size=13))
        lo, w = float(rng.uniform(0, 2)), float(rng.uniform(0.1, 3))
        flags = (bool(rng.integers(2)), bool(rng.integers(2)))
        z = sg.eventually(s, lo, lo + w, *flags)
        for x in rng.uniform(0, t[-1], 5):
            assert sg.window_value(s, float(x), lo, lo + w, *flags) == pytest.approx(
                z.at(float(x)), abs=1e-12
            )


def test_until_open_lower_bound_needs_a_later_witness() -> None:
    """ψ holds only at t (a jump up at one point): U_[0,1] holds, U_(0,1] does not (robustness -inf)."""
    t = np.array([0.0, 1.0, 2.0])
    psi = sg.Signal(t, np.array([1.0, -INF, -INF]), np.array([-INF, -INF]), np.array([-INF, -INF]), None)
    phi = sg.from_samples(t, np.array([2.0, 2.0, 2.0]))
    assert sg.until(phi, psi, 0, 1, True, True).at(0.0) == 1.0
    assert sg.until(phi, psi, 0, 1, False, True).at(0.0) == -INF


@given(
    steps=st.lists(st.sampled_from([0.125, 0.25, 0.5, 1.0, 1e-9, 3.0]), min_size=0, max_size=30),
    width=st.sampled_from([0.0, 1e-10, 0.25, 0.5, 1.0, 2.75, 1e9]),
    t0=st.sampled_from([0.0, 1e6, -3.5]),
)
def test_window_grid_equals_merge_and_search(steps: list[float], width: float, t0: float) -> None:
    """The one-search event grid of a window equals the merge plus two binary searches (duplicates too)."""
    t = t0 + np.cumsum(np.array([0.0, *steps]))
    t = t[np.concatenate(([True], t[1:] > t[:-1]))]  # rounding at 1e6 may merge tiny steps
    sk = t - width
    got = sg._window_grid(t, sk)
    want = window_grid_reference(t, sk)
    for x, y in zip(got, want, strict=True):
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)


@given(
    vals=st.lists(st.sampled_from([-1.0, -0.0, 0.0, 2.0, -INF, INF]), min_size=1, max_size=70), data=st.data()
)
def test_range_max_sliding_windows_equal_lemire(vals: list[float], data: st.DataObject) -> None:
    """Fixed-width windows truncated at the end (the top level answered without sorting) equal the wedge."""
    n = len(vals)
    w = data.draw(st.integers(1, n))
    lo = np.arange(n)
    hi = np.minimum(lo + w, n)
    got = sg._range_max(np.array(vals), lo, hi)
    assert got.tolist() == sliding_max_lemire(vals, lo.tolist(), hi.tolist())
    full = sg._range_max(np.array(vals), lo[: n - w + 1], hi[: n - w + 1])  # every query on one level
    assert full.tolist() == sliding_max_lemire(vals, lo[: n - w + 1].tolist(), hi[: n - w + 1].tolist())


def test_compaction_phantoms_stand_for_flat_infinite_points() -> None:
    """``phantom=X`` gives the compaction of the signal with X more flat ``+inf`` points (the decision to
    run a second pass counts them): a near-flat point next to a flat one goes in pass 2 only."""
    eps = np.finfo(float).eps
    kinks = 100
    v = np.concatenate(([1 + 2 * eps, 1.0, 1.0, 1.0], (np.arange(kinks) % 2) * 3.0 + 5.0))
    t = np.arange(v.shape[0], dtype=float)
    for x in (0, 1, 10, 200):
        # the same signal followed by a +inf run with x interior points
        t2 = np.concatenate((t, t[-1] + 1 + np.arange(x + 2)))
        v2 = np.concatenate((v, np.full(x + 2, INF)))
        a2 = np.concatenate((v[:-1], [-7.0], np.full(x + 1, INF)))
        b2 = np.concatenate((v[1:], [-7.0], np.full(x + 1, INF)))
        orig = sg.Signal(t2, v2, a2, b2, None)
        tr = np.concatenate((t, t2[[-x - 2, -1]]))
        vr = np.concatenate((v, [INF, INF]))
        thin = sg.Signal(
            tr, vr, np.concatenate((v[:-1], [-7.0, INF])), np.concatenate((v[1:], [-7.0, INF])), None
        )
        want = sg._compact(orig)
        got = sg._compact(thin, phantom=x)
        for f in ("t", "v", "a", "b"):
            np.testing.assert_array_equal(getattr(got, f), getattr(want, f))
    assert 1.0 not in sg._compact(thin, phantom=200).t.tolist()  # pass 2 ran: the near-flat point went
    assert 1.0 in sg._compact(thin).t.tolist()


@st.composite
def plus_inf_runs(draw: st.DrawFn) -> sg.Signal:
    """A PL signal that is ``+inf`` outside a few closed runs (a negated task atom), with plateaus and ramps."""
    n = draw(st.integers(2, 40))
    steps = draw(st.lists(st.sampled_from([0.25, 0.5, 1.0, 0.3, 1e-3]), min_size=n - 1, max_size=n - 1))
    t = np.cumsum(np.array([0.0, *steps]))
    kind = draw(st.lists(st.sampled_from(["flat", "ramp", "curve", "int"]), min_size=n, max_size=n))
    ints = draw(st.lists(st.integers(-2, 2), min_size=n, max_size=n))
    v = np.array(
        [{"flat": 1.0, "ramp": 0.37 * x + 0.1, "curve": math.sqrt(x + 1), "int": float(i)}[k]
         for k, x, i in zip(kind, t, ints, strict=True)]
    )  # fmt: skip
    act = np.zeros(n, dtype=bool)
    for lo, w in draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n)), min_size=1, max_size=3)):
        act[lo : lo + w] = True
    seg = act[:-1]
    pts = act.copy()
    pts[1:] |= seg
    tail = draw(st.sampled_from([None, None, INF, -INF, 0.5]))
    return sg.Signal(t, np.where(pts, v, INF), np.where(seg, v[:-1], INF), np.where(seg, v[1:], INF), tail)


@given(
    s=plus_inf_runs(),
    width=st.sampled_from([1e-3, 0.3, 0.75, 1.0, 2.5, 7.0]),
    lc=st.booleans(),
    hc=st.booleans(),
)
def test_sup_window_thinning_changes_no_bit(s: sg.Signal, width: float, lc: bool, hc: bool) -> None:
    """Dropping the interior of the ``+inf`` runs before a window gives the same signal, bit for bit."""
    got = sg._sup_window(s, lc, width, hc)
    want = sg._sup_window(s, lc, width, hc, thin=False)
    for f in ("t", "v", "a", "b"):
        x, y = getattr(got, f), getattr(want, f)
        np.testing.assert_array_equal(x, y)
        assert np.signbit(x).tolist() == np.signbit(y).tolist()
    assert got.tail == want.tail


@st.composite
def jump_signals(draw: st.DrawFn, n: int) -> sg.Signal:
    """PL signals with jumps and ±inf pieces on the grid 0..n-1 (integer values, so ties and ±0 occur)."""
    vals = st.sampled_from([-2.0, -1.0, -0.0, 0.0, 0.5, 1.0, 2.0, -INF, INF])
    v = np.array(draw(st.lists(vals, min_size=n, max_size=n)))
    a = np.array(draw(st.lists(vals, min_size=n - 1, max_size=n - 1)))
    b = np.array(draw(st.lists(vals, min_size=n - 1, max_size=n - 1)))
    inf = ~(np.isfinite(a) & np.isfinite(b))
    b[inf] = a[inf]  # an infinite piece is constant
    return sg.Signal(np.arange(n, dtype=float), v, a, b, None)


@given(
    data=st.data(),
    n=st.integers(2, 12),
    hi=st.sampled_from([0.25, 1.0, 2.5, INF]),
    lc=st.booleans(),
    hc=st.booleans(),
    tail=st.sampled_from([None, -INF, INF, 0.0]),
)
def test_until_start_value_equals_the_until_signal(
    data: st.DataObject, n: int, hi: float, lc: bool, hc: bool, tail: float | None
) -> None:
    """The root shortcut for ``φ U_<0,b> ψ`` at t0 is the Until signal's value at t0, bit for bit."""
    f = data.draw(jump_signals(n))
    g = data.draw(jump_signals(n))
    f, g = sg.Signal(f.t, f.v, f.a, f.b, tail), sg.Signal(g.t, g.v, g.a, g.b, tail)
    got = sg.until_start_value(f, g, hi, lc, hc is True and not math.isinf(hi))
    want = sg.until(f, g, 0.0, hi, lc, hc is True and not math.isinf(hi)).at(0.0)
    assert got == want or (math.isnan(got) and math.isnan(want))
    assert math.copysign(1, got) == math.copysign(1, want)


@given(
    data=st.data(),
    n=st.integers(2, 12),
    block=st.integers(1, 5),
    strict=st.booleans(),
    tail=st.sampled_from([None, -INF, INF, 0.0]),
)
def test_until_start_chain_in_blocks_changes_no_bit(
    data: st.DataObject, n: int, block: int, strict: bool, tail: float | None
) -> None:
    """The start-only clamp chain run block by block gives the value of one scan of the whole chain."""
    f = data.draw(jump_signals(n))
    g = data.draw(jump_signals(n))
    f, g = sg.Signal(f.t, f.v, f.a, f.b, tail), sg.Signal(g.t, g.v, g.a, g.b, tail)
    p = sg._pair(f, g)
    m = p.t.shape[0]
    z_tail = -INF if tail is None else tail
    rb = slice(None, None, -1)
    los = [p.gv[m - 1 : m]]
    his = [p.fv[m - 1 : m]]
    if m > 1:
        los.append(np.stack((p.gb[rb], p.ga[rb], p.gv[: m - 1][rb]), axis=1).reshape(-1))
        his.append(np.stack((p.fb[rb], p.fa[rb], p.fv[: m - 1][rb]), axis=1).reshape(-1))
    out = sg._clip_scan(np.concatenate(los), np.concatenate(his), z_tail)
    if strict:
        want = float(np.minimum(p.fv[:1], out[-2:-1] if m > 1 else np.array([z_tail]))[0])
    else:
        want = float(out[-1])
    old = sg._CHAIN_BLOCK
    try:
        sg._CHAIN_BLOCK = block
        got = sg._until_start(p, m, z_tail, strict)
    finally:
        sg._CHAIN_BLOCK = old
    assert got == want or (math.isnan(got) and math.isnan(want))
    assert math.copysign(1, got) == math.copysign(1, want)


@given(
    xs=st.lists(st.sampled_from([0.25, 0.5, 1.0, 0.1, 0.3]), min_size=0, max_size=15),
    ys=st.lists(st.sampled_from([0.25, 0.5, 1.0, 0.2, 0.7]), min_size=0, max_size=15),
)
def test_union_grid_equals_union1d_and_searches(xs: list[float], ys: list[float]) -> None:
    """``_pair``'s union grid of two signals on one domain: ``np.union1d`` and two binary searches."""
    x = np.cumsum(np.array([0.0, *xs]))
    y = np.cumsum(np.array([0.0, *ys]))
    y = y * (x[-1] / y[-1]) if y[-1] > 0 else y
    if y.shape[0] > 1 and x.shape[0] > 1:
        y[-1] = x[-1]
    if x.shape[0] == 1 or y.shape[0] == 1:
        x, y = x[:1], y[:1]
    y = y[np.concatenate(([True], y[1:] > y[:-1]))]
    u, kx, on_x, ky, on_y = sg._window_grid(x, y)
    want = np.union1d(x, y)
    np.testing.assert_array_equal(u, want)
    np.testing.assert_array_equal(kx, np.searchsorted(x, want, side="right") - 1)
    np.testing.assert_array_equal(ky, np.searchsorted(y, want, side="right") - 1)
    np.testing.assert_array_equal(on_x, x[kx] == want)
    np.testing.assert_array_equal(on_y, y[ky] == want)


@pytest.mark.parametrize("n", [3, 40, 400])
def test_cross_inserts_like_np_insert(n: int) -> None:
    """Both ways of placing the crossings (runs for a few, a slot mask for many) equal ``np.insert``."""
    rng = np.random.default_rng(n)
    u = np.cumsum(rng.uniform(0.1, 1.0, n))
    f = sg.from_samples(u, rng.normal(size=n))
    g = sg.from_samples(u, rng.normal(size=n))
    p = sg._cross(u, f.v, f.a, f.b, g.v, g.a, g.b)
    j = p.cut
    assert j.size > 0
    fc = p.fv[j + 1 + np.arange(j.size)]
    gc = p.gv[j + 1 + np.arange(j.size)]
    c = p.t[j + 1 + np.arange(j.size)]
    want = (
        np.insert(u, j + 1, c),
        np.insert(f.v, j + 1, fc),
        np.insert(f.a, j + 1, fc),
        np.insert(f.b, j, fc),
        np.insert(g.v, j + 1, gc),
        np.insert(g.a, j + 1, gc),
        np.insert(g.b, j, gc),
    )
    got = (p.t, p.fv, p.fa, p.fb, p.gv, p.ga, p.gb)
    for x, y in zip(got, want, strict=True):
        np.testing.assert_array_equal(x, y)
    if n == 400:
        assert j.size > 64  # the slot-mask path


@st.composite
def jittered_jump_signals(draw: st.DrawFn, n: int) -> sg.Signal:
    """:func:`jump_signals` on an uneven grid (steps 0.25 .. 1.5, so shifted ends fall on and off it)."""
    s = draw(jump_signals(n))
    steps = draw(st.lists(st.sampled_from([0.25, 0.5, 0.75, 1.0, 1.5]), min_size=n - 1, max_size=n - 1))
    return sg.Signal(np.concatenate(([0.0], np.cumsum(steps))), s.v, s.a, s.b, None)


@given(
    data=st.data(),
    n=st.integers(3, 14),
    width=st.sampled_from([0.25, 0.5, 1.0, 1.3, 2.5, 4.0, 40.0]),
    lc=st.booleans(),
    hc=st.booleans(),
    tail=st.sampled_from([None, -INF, INF, 0.0]),
)
def test_window_start_value_is_the_window_signal_at_t0_bit_for_bit(
    data: st.DataObject, n: int, width: float, lc: bool, hc: bool, tail: float | None
) -> None:
    """``_sup_window_start`` is ``_sup_window(...).v[0]`` (the root shortcut of a bounded Until's window)."""
    s = data.draw(jittered_jump_signals(n))
    s = sg.Signal(s.t, s.v, s.a, s.b, tail)
    got = sg._sup_window_start(s, lc, width, hc)
    want = float(sg._sup_window(s, lc, width, hc).v[0])
    assert got == want or (math.isnan(got) and math.isnan(want))
    assert math.copysign(1, got) == math.copysign(1, want)


@given(data=st.data(), n=st.integers(2, 14), block=st.integers(1, 5))
def test_resampling_in_blocks_changes_no_bit(data: st.DataObject, n: int, block: int) -> None:
    """``_resample`` block by block gives the arrays of one pass over the whole grid."""
    s = data.draw(jittered_jump_signals(n))
    extra = data.draw(st.lists(st.floats(0.0, float(s.t[-1])), max_size=8))
    u = np.union1d(s.t, np.array(extra, dtype=float))
    old = sg._BLOCK
    try:
        sg._BLOCK = 1 << 30
        want = sg._resample(s, u)
        sg._BLOCK = block
        got = sg._resample(s, u)
    finally:
        sg._BLOCK = old
    for x, y in zip(got, want, strict=True):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(np.signbit(x), np.signbit(y))


def test_negating_a_sampled_signal_keeps_its_limits_views() -> None:
    """``negate`` of a :func:`from_samples` signal: one array, its limits views of it, the same floats."""
    rng = np.random.default_rng(5)
    s = sg.from_samples(np.arange(6.0), rng.normal(size=6))
    z = sg.negate(s)
    assert np.shares_memory(z.a, z.v) and np.shares_memory(z.b, z.v)
    np.testing.assert_array_equal(z.v, -s.v)
    np.testing.assert_array_equal(z.a, -s.a)
    np.testing.assert_array_equal(z.b, -s.b)
    jump = sg.Signal(s.t, s.v, s.a.copy(), s.b.copy(), None)
    assert not np.shares_memory(sg.negate(jump).a, sg.negate(jump).v)
    np.testing.assert_array_equal(sg.negate(sg.negate(s)).v, s.v)


@given(
    data=st.data(),
    n=st.integers(2, 14),
    width=st.sampled_from([0.25, 1.0, 1.3, 2.5, INF]),
    lc=st.booleans(),
    hc=st.booleans(),
    block=st.integers(1, 4),
)
def test_windows_in_blocks_change_no_bit(
    data: st.DataObject, n: int, width: float, lc: bool, hc: bool, block: int
) -> None:
    """The window signal computed with tiny blocks (grid values, sliding maxima) is the one of one pass."""
    s = data.draw(jittered_jump_signals(n))
    old = sg._BLOCK
    try:
        sg._BLOCK = 1 << 30
        want = sg._sup_window(s, lc, width, hc)
        sg._BLOCK = block
        got = sg._sup_window(s, lc, width, hc)
    finally:
        sg._BLOCK = old
    for x, y in zip((got.t, got.v, got.a, got.b), (want.t, want.v, want.a, want.b), strict=True):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(np.signbit(x), np.signbit(y))
