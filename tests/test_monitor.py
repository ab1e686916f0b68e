"""Semantics of mitlnav.check.monitor against brute-force oracles written from the definitions.

Two oracles, both independent of mitlnav.check.signals:

* **Half-grid oracle (exact).** Signals are step functions with jumps on the integer grid: a value at
  every integer and a constant on every open cell ``(k, k+1)``; interval bounds are integers. Then every
  subformula's value and truth are again constant on open cells (Maler–Nickovic's operations keep the
  endpoints on the grid), so evaluating the *definitions* at the half-grid (points = even indices, cell
  midpoints = odd indices) is exact. A window end that falls on a cell midpoint (odd index) behaves as
  closed whatever its flag (the rest of the cell is inside), one on a grid point follows its flag. The
  unknown future after T is one extra "tail" cell. This exercises jumps, ±inf, open / closed / half-open
  / unbounded intervals and all three completions.
* **Dense-grid oracle** for continuous piecewise-linear signals whose breakpoints lie on the grid: sup and
  inf over windows with integer ends are attained at grid points, so F and G are exact at grid times.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from sigtools import values
from strategies import formulas

from mitlnav.check import signals as sg
from mitlnav.check.monitor import evaluate, robustness, robustness_at, satisfaction, satisfied_at
from mitlnav.errors import SpecError
from mitlnav.mitl.passes import normalize
from mitlnav.mitl.syntax import (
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
    Until,
)

NAMES = ("p", "q", "r")
N = 8  # grid 0..N


@st.composite
def int_intervals(draw: st.DrawFn, max_lo: int = 3, max_width: int = 3) -> Interval:
    lo = draw(st.integers(0, max_lo))
    if draw(st.integers(0, 4)) == 0:
        return Interval(lo, math.inf, draw(st.booleans()), False)
    hi = lo + draw(st.integers(1, max_width))
    return Interval(lo, hi, draw(st.booleans()), draw(st.booleans()))


VALUES = st.sampled_from([-2.0, -1.0, 0.0, 1.0, 2.0, 3.0, -math.inf, math.inf])


@st.composite
def step_signals(draw: st.DrawFn) -> np.ndarray:
    """A half-grid array of length 2N+1: H[2k] value at k, H[2k+1] value on (k, k+1)."""
    return np.array(draw(st.lists(VALUES, min_size=2 * N + 1, max_size=2 * N + 1)))


def to_signal(h: np.ndarray) -> sg.Signal:
    t = np.arange(N + 1, dtype=float)
    cells = h[1::2]
    return sg.Signal(t, h[0::2].copy(), cells.copy(), cells.copy(), None)


# ------------------------------------------------------------------------------------------------ oracle


class Oracle:
    """Definitions evaluated on the half-grid plus a tail cell (None = truncated, finite-trace semantics)."""

    def __init__(self, atoms: dict[str, np.ndarray]) -> None:
        self.atoms = atoms
        self.n = len(next(iter(atoms.values())))  # 2 * (grid size) + 1

    def _window(self, i: int, itv: Interval) -> tuple[list[int], bool]:
        lo = i + 2 * int(itv.lo)
        hi = math.inf if math.isinf(itv.hi) else i + 2 * int(itv.hi)
        ks: list[int] = []
        for k in range(lo, min(self.n - 1, int(min(hi, 10**9))) + 1):
            if k == lo and not itv.lo_closed and k % 2 == 0:
                continue
            if k == hi and not itv.hi_closed and k % 2 == 0:
                continue
            ks.append(k)
        tail = hi > self.n - 1
        return ks, tail

    def rob(self, f: Formula, mode: str) -> tuple[np.ndarray, float | None]:
        flip = {"finite": "finite", "low": "high", "high": "low"}
        match f:
            case Prop(name):
                tail = None if mode == "finite" else (-math.inf if mode == "low" else math.inf)
                return self.atoms[name], tail
            case Const(value):
                v = math.inf if value else -math.inf
                return np.full(self.n, v), (None if mode == "finite" else v)
            case Not(arg):
                a, t = self.rob(arg, flip[mode])
                return -a, (None if t is None else -t)
            case And(args) | Or(args):
                op = min if isinstance(f, And) else max
                vals = [self.rob(a, mode) for a in args]
                arr = vals[0][0]
                tail = vals[0][1]
                for a, t in vals[1:]:
                    arr = np.minimum(arr, a) if op is min else np.maximum(arr, a)
                    tail = None if tail is None else op(tail, t)
                return arr, tail
            case Implies(lhs, rhs):
                return self.rob(Or((Not(lhs), rhs)), mode)
            case Eventually(itv, arg) | Always(itv, arg):
                a, t = self.rob(arg, mode)
                ev = isinstance(f, Eventually)
                out = np.empty(self.n)
                for i in range(self.n):
                    ks, tail = self._window(i, itv)
                    vals = [a[k] for k in ks] + ([t] if tail and t is not None else [])
                    out[i] = (max(vals) if ev else min(vals)) if vals else (-math.inf if ev else math.inf)
                return out, t
            case Until(lhs, itv, rhs):
                a, ta = self.rob(lhs, mode)
                b, tb = self.rob(rhs, mode)
                out = np.empty(self.n)
                for i in range(self.n):
                    ks, tail = self._window(i, itv)
                    best = -math.inf
                    for k in ks:
                        best = max(best, min(b[k], float(np.min(a[i : k + 1]))))
                    if tail and ta is not None and tb is not None:
                        best = max(best, min(tb, ta, float(np.min(a[i:]))))
                    out[i] = best
                return out, (None if ta is None or tb is None else min(ta, tb))
        raise AssertionError(f)

    def sat(self, f: Formula, mode: str) -> tuple[np.ndarray, bool | None]:
        flip = {"finite": "finite", "low": "high", "high": "low"}
        match f:
            case Prop(name):
                tail = None if mode == "finite" else (mode == "high")
                return self.atoms[name] >= 0, tail
            case Const(value):
                return np.full(self.n, value), (None if mode == "finite" else value)
            case Not(arg):
                a, t = self.sat(arg, flip[mode])
                return ~a, (None if t is None else not t)
            case And(args) | Or(args):
                vals = [self.sat(a, mode) for a in args]
                arr, tail = vals[0]
                for a, t in vals[1:]:
                    arr = (arr & a) if isinstance(f, And) else (arr | a)
                    if tail is not None:
                        tail = (tail and t) if isinstance(f, And) else (tail or t)
                return arr, tail
            case Implies(lhs, rhs):
                return self.sat(Or((Not(lhs), rhs)), mode)
            case Eventually(itv, arg) | Always(itv, arg):
                a, t = self.sat(arg, mode)
                ev = isinstance(f, Eventually)
                out = np.empty(self.n, dtype=bool)
                for i in range(self.n):
                    ks, tail = self._window(i, itv)
                    vals = [bool(a[k]) for k in ks] + ([t] if tail and t is not None else [])
                    out[i] = any(vals) if ev else all(vals)
                return out, t
            case Until(lhs, itv, rhs):
                a, ta = self.sat(lhs, mode)
                b, tb = self.sat(rhs, mode)
                out = np.empty(self.n, dtype=bool)
                for i in range(self.n):
                    ks, tail = self._window(i, itv)
                    ok = any(bool(b[k]) and bool(np.all(a[i : k + 1])) for k in ks)
                    if tail and ta is not None and tb is not None:
                        ok = ok or (tb and ta and bool(np.all(a[i:])))
                    out[i] = ok
                return out, (None if ta is None or tb is None else (ta and tb))
        raise AssertionError(f)


HALF = np.arange(2 * N + 1) / 2.0

small_formulas = formulas(NAMES, max_depth=3, max_leaves=5, interval_strategy=int_intervals())


@given(phi=small_formulas, data=st.data())
def test_robustness_equals_half_grid_oracle(phi: Formula, data: st.DataObject) -> None:
    """Robustness, every operator and interval form, jumps and ±inf, all three completions: exact."""
    hs = {n: data.draw(step_signals(), label=n) for n in NAMES}
    atoms = {n: to_signal(h) for n, h in hs.items()}
    oracle = Oracle(hs)
    for mode in ("finite", "low", "high"):
        got = robustness(phi, atoms, mode)  # type: ignore[arg-type]
        want, want_tail = oracle.rob(phi, mode)
        np.testing.assert_array_equal(values(got, HALF), want, err_msg=f"mode {mode}")
        assert got.tail == want_tail
        for i in (0, 3, 8, 2 * N):  # the root-only evaluation used by the verdict
            assert robustness_at(phi, atoms, float(HALF[i]), mode) == want[i]  # type: ignore[arg-type]


@given(phi=small_formulas, data=st.data())
def test_satisfaction_equals_half_grid_oracle(phi: Formula, data: st.DataObject) -> None:
    """Boolean interval sets (Maler–Nickovic) against the definitions: exact at points and on cells."""
    hs = {n: data.draw(step_signals(), label=n) for n in NAMES}
    atoms = {n: to_signal(h) for n, h in hs.items()}
    oracle = Oracle(hs)
    for mode in ("finite", "low", "high"):
        got = satisfaction(phi, atoms, mode)  # type: ignore[arg-type]
        want, want_tail = oracle.sat(phi, mode)
        assert [got.contains(float(s)) for s in HALF] == want.tolist(), mode
        for i in (0, 3, 8, 2 * N):
            assert satisfied_at(phi, atoms, float(HALF[i]), mode) == want[i]  # type: ignore[arg-type]
        if want_tail is not None:
            assert got.contains(N + 0.5) == want_tail


# ------------------------------------------------------------------------------------------------ continuous PL


@st.composite
def pl_signals(draw: st.DrawFn, n: int = 13) -> sg.Signal:
    """Continuous PL signals with random (non-uniform) breakpoints and values."""
    gaps = draw(st.lists(st.floats(0.05, 2.0), min_size=n - 1, max_size=n - 1))
    t = np.concatenate(([0.0], np.cumsum(gaps)))
    v = draw(st.lists(st.floats(-3, 3, allow_nan=False), min_size=n, max_size=n))
    return sg.from_samples(t, np.array(v))


def _domain_matched(sigs: dict[str, sg.Signal]) -> dict[str, sg.Signal]:
    """Rescale all signals to the first one's domain [0, T] (the monitor needs one domain)."""
    ref = next(iter(sigs.values()))
    out = {}
    for k, s in sigs.items():
        t = s.t * (ref.end / s.end)
        t[-1] = ref.end
        out[k] = sg.from_samples(t, s.v)
    return out


@given(phi=formulas(NAMES, max_depth=3, max_leaves=6), data=st.data())
def test_boolean_verdict_is_the_sign_of_robustness(phi: Formula, data: st.DataObject) -> None:
    """ρ > 0 ⇒ satisfied and ρ < 0 ⇒ violated (Fainekos–Pappas soundness), with crossings solved exactly."""
    atoms = _domain_matched({n: data.draw(pl_signals(), label=n) for n in NAMES})
    t_end = atoms["p"].end
    for mode in ("finite", "low", "high"):
        rho = robustness(phi, atoms, mode)  # type: ignore[arg-type]
        sat = satisfaction(phi, atoms, mode)  # type: ignore[arg-type]
        for s in (0.0, 0.37 * t_end, 0.81 * t_end):
            r = rho.at(s)
            if abs(r) > 1e-9:
                assert sat.contains(s) == (r > 0), (mode, s, r)


@st.composite
def task_like_signals(draw: st.DrawFn, n: int = 13) -> sg.Signal:
    """Continuous PL pieces on random closed runs of samples, ``-inf`` elsewhere (a Q atom's shape)."""
    s = draw(pl_signals(n))
    seg = np.array(draw(st.lists(st.booleans(), min_size=n - 1, max_size=n - 1)))
    pts = np.zeros(n, dtype=bool)
    pts[:-1] |= seg
    pts[1:] |= seg
    return sg.Signal(
        s.t, np.where(pts, s.v, -math.inf), np.where(seg, s.a, -math.inf), np.where(seg, s.b, -math.inf)
    )


@given(phi=formulas(NAMES, max_depth=3, max_leaves=6), data=st.data())
def test_sign_of_robustness_with_task_shaped_jumps(phi: Formula, data: st.DataObject) -> None:
    """The soundness law again, with Q-atom-shaped signals (finite on closed runs, -inf outside): the
    jumps make open and closed window ends differ, and robustness must follow the Boolean side."""
    raw = {"p": data.draw(pl_signals(), label="p"), "q": data.draw(task_like_signals(), label="q")}
    raw["r"] = data.draw(task_like_signals(), label="r")
    ref = raw["p"]
    atoms = {k: sg.Signal(ref.t, s.v, s.a, s.b) for k, s in raw.items()}  # one common grid
    for mode in ("finite", "low", "high"):
        rho = robustness(phi, atoms, mode)  # type: ignore[arg-type]
        sat = satisfaction(phi, atoms, mode)  # type: ignore[arg-type]
        for s in (0.0, float(ref.t[3]), 0.5 * ref.end):
            r = rho.at(s)
            if abs(r) > 1e-9:
                assert sat.contains(s) == (r > 0), (mode, s, r)


@given(
    f=pl_signals(),
    lo=st.integers(0, 3),
    w=st.one_of(st.integers(1, 4).map(float), st.just(math.inf)),
    flags=st.tuples(st.booleans(), st.booleans()),
)
def test_windows_on_continuous_signals_equal_dense_grid_oracle(
    f: sg.Signal, lo: int, w: float, flags: tuple[bool, bool]
) -> None:
    """F and G over continuous PL signals: exact at grid times; open and closed ends agree (docs/semantics.md §4)."""
    t = np.round(f.t * 4) / 4  # breakpoints on the quarter grid
    keep = np.concatenate(([True], t[1:] > t[:-1]))
    f = sg.from_samples(t[keep], f.v[keep])
    grid = np.arange(0, f.end + 1e-9, 0.25)
    vals = values(f, grid)
    itv = Interval(lo, lo + w, flags[0], flags[1] and math.isfinite(w))
    got_f = robustness(Eventually(itv, Prop("p")), {"p": f})
    got_g = robustness(Always(itv, Prop("p")), {"p": f})
    for i, s in enumerate(grid):
        inside = (grid >= s + lo) & (grid <= s + lo + w)
        if not itv.lo_closed and s + lo >= f.end:
            inside[:] = False  # (T, ...) truncated to the trace is empty
        want_f = vals[inside].max() if inside.any() else -math.inf
        want_g = vals[inside].min() if inside.any() else math.inf
        assert got_f.at(s) == pytest.approx(want_f, abs=1e-12), (i, s)
        assert got_g.at(s) == pytest.approx(want_g, abs=1e-12), (i, s)


@given(f=pl_signals(n=9), g=pl_signals(n=9), lo=st.integers(0, 2), w=st.sampled_from([1.0, 2.5, math.inf]))
def test_until_on_continuous_signals_equals_dense_grid_oracle(
    f: sg.Signal, g: sg.Signal, lo: int, w: float
) -> None:
    """ρ(φ U_[a,b] ψ) against ``sup_t' min(ψ(t'), inf_[t,t'] φ)`` on a fine grid (error <= slope · step)."""
    atoms = _domain_matched({"p": f, "q": g})
    f, g = atoms["p"], atoms["q"]
    z = robustness(Until(Prop("p"), Interval(lo, lo + w), Prop("q")), atoms)
    step = 1e-3
    fine = np.arange(0, f.end, step)
    fine = np.append(fine, f.end)
    fv, gv = values(f, fine), values(g, fine)
    slope = max(np.max(np.abs(np.diff(f.v) / np.diff(f.t))), np.max(np.abs(np.diff(g.v) / np.diff(g.t))))
    for s in (0.0, f.end * 0.3, f.end * 0.6):
        i0 = int(np.searchsorted(fine, s))
        run = np.minimum.accumulate(fv[i0:])
        cand = np.minimum(gv[i0:], run)
        rel = fine[i0:] - s
        inside = (rel >= lo - 1e-12) & (rel <= lo + w + 1e-12)
        want = cand[inside].max() if inside.any() else -math.inf
        got = z.at(s)
        if math.isinf(want):
            assert got == want
        else:
            assert abs(got - want) <= 2 * slope * step + 1e-9, (s, got, want)


# ------------------------------------------------------------------------------------------------ laws


def _robust_equal(a: sg.Signal, b: sg.Signal, times: np.ndarray) -> None:
    np.testing.assert_allclose(values(a, times), values(b, times), rtol=0, atol=1e-9)


@given(phi=formulas(NAMES, max_depth=3, max_leaves=6), data=st.data())
def test_normalize_preserves_robustness_and_satisfaction(phi: Formula, data: st.DataObject) -> None:
    """``normalize`` (desugar, NNF, flatten) keeps the meaning: robustness and the Boolean verdict."""
    atoms = _domain_matched({n: data.draw(pl_signals(n=7), label=n) for n in NAMES})
    times = np.linspace(0, atoms["p"].end, 23)
    psi = normalize(phi)
    for mode in ("finite", "low", "high"):
        _robust_equal(robustness(phi, atoms, mode), robustness(psi, atoms, mode), times)  # type: ignore[arg-type]
        a = satisfaction(phi, atoms, mode)  # type: ignore[arg-type]
        b = satisfaction(psi, atoms, mode)  # type: ignore[arg-type]
        assert a.pieces == b.pieces


@given(itv=int_intervals(), data=st.data())
def test_eventually_is_true_until_and_always_is_its_dual(itv: Interval, data: st.DataObject) -> None:
    """``F_I φ = ⊤ U_I φ`` and ``G_I φ = ¬(⊤ U_I ¬φ)``: two independent code paths (window vs Until)."""
    h = data.draw(step_signals())
    atoms = {"p": to_signal(h)}
    p = Prop("p")
    for mode in ("finite", "low", "high"):
        f1 = robustness(Eventually(itv, p), atoms, mode)  # type: ignore[arg-type]
        f2 = robustness(Until(Const(True), itv, p), atoms, mode)  # type: ignore[arg-type]
        np.testing.assert_array_equal(values(f1, HALF), values(f2, HALF))
        g1 = robustness(Always(itv, p), atoms, mode)  # type: ignore[arg-type]
        g2 = robustness(Not(Until(Const(True), itv, Not(p))), atoms, mode)  # type: ignore[arg-type]
        np.testing.assert_array_equal(values(g1, HALF), values(g2, HALF))
        s1 = satisfaction(Eventually(itv, p), atoms, mode)  # type: ignore[arg-type]
        s2 = satisfaction(Until(Const(True), itv, p), atoms, mode)  # type: ignore[arg-type]
        assert s1.pieces == s2.pieces


@given(data=st.data())
def test_de_morgan(data: st.DataObject) -> None:
    """``¬(p ∧ q) = ¬p ∨ ¬q``: intersection (two-pointer sweep) vs union (coalescing) of interval sets."""
    atoms = {n: to_signal(data.draw(step_signals(), label=n)) for n in ("p", "q")}
    p, q = Prop("p"), Prop("q")
    lhs = Not(And((p, q)))
    rhs = Or((Not(p), Not(q)))
    assert satisfaction(lhs, atoms).pieces == satisfaction(rhs, atoms).pieces
    np.testing.assert_array_equal(values(robustness(lhs, atoms), HALF), values(robustness(rhs, atoms), HALF))


# ------------------------------------------------------------------------------------------------ units


def _sig(t: list[float], v: list[float]) -> sg.Signal:
    return sg.from_samples(np.array(t), np.array(v))


def test_until_is_non_strict_at_the_witness() -> None:
    """Def. 3: ``φ U ψ`` needs φ at the witness too; ¬B must hold when A's task begins (pitfall 1)."""
    phi = _sig([0, 1, 2], [1, 1, -1])  # φ true on [0, 1.5]
    psi = _sig([0, 1, 2], [-1, -1, 1])  # ψ true on [1.5, 2]
    atoms = {"p": phi, "q": psi}
    s = satisfaction(Until(Prop("p"), Interval(0, 5), Prop("q")), atoms)
    assert s.contains(0.0)  # witness t' = 1.5 where both hold
    phi2 = _sig([0, 1, 2], [1, 1, -1.0000001])
    atoms2 = {"p": phi2, "q": _sig([0, 1, 2], [-1, -1, 0.9999999])}
    assert not satisfaction(Until(Prop("p"), Interval(0, 5), Prop("q")), atoms2).contains(0.0)


def test_open_and_closed_windows_differ_only_on_the_boolean_side() -> None:
    """p touches 0 exactly at t = 2 (a degenerate [2, 2] set): F[0,2] p holds at 0, F[0,2) p does not."""
    p = _sig([0, 2, 4], [-1, 0, -1])
    atoms = {"p": p}
    closed = Eventually(Interval(0, 2, True, True), Prop("p"))
    open_ = Eventually(Interval(0, 2, True, False), Prop("p"))
    assert satisfaction(closed, atoms).contains(0.0)
    assert not satisfaction(open_, atoms).contains(0.0)
    assert robustness(closed, atoms).at(0.0) == robustness(open_, atoms).at(0.0) == 0.0


def test_task_atom_jumps_make_open_windows_exact() -> None:
    """A Q-style signal (finite on the closed [1, 2], -inf elsewhere): sup over (0, 1) is -inf, over (0, 1] not."""
    t = np.array([0.0, 1.0, 2.0, 3.0])
    s = sg.Signal(t, np.array([-math.inf, 0.5, 0.5, -math.inf]), np.array([-math.inf, 0.5, -math.inf]),
                  np.array([-math.inf, 0.5, -math.inf]), None)  # fmt: skip
    atoms = {"q": s}
    assert robustness(Eventually(Interval(0, 1, False, False), Prop("q")), atoms).at(0.0) == -math.inf
    assert robustness(Eventually(Interval(0, 1, False, True), Prop("q")), atoms).at(0.0) == 0.5
    assert satisfaction(Always(Interval(1, 2), Prop("q")), atoms).contains(0.0)
    assert not satisfaction(Always(Interval(1, 2.5), Prop("q")), atoms).contains(0.0)


def test_three_valued_evaluation_never_holds_the_last_value() -> None:
    """F[0,10] p on a trace of length 4 where p never holds: undecided, not violated (no padding)."""
    atoms = {"p": _sig([0, 4], [-1, -1])}
    ev = evaluate(Eventually(Interval(0, 10), Prop("p")), atoms)
    # pessimistic completion: p false after T, so the best value is the trace's -1; optimistic: +inf
    assert ev.satisfied is None and ev.low == -1.0 and ev.high == math.inf
    assert not ev.finite
    ev2 = evaluate(Eventually(Interval(0, 10), Prop("p")), {"p": _sig([0, 4], [-1, 1])})
    assert ev2.satisfied is True and ev2.robustness == 1.0
    ev3 = evaluate(Always(Interval(0, 10), Prop("p")), {"p": _sig([0, 4], [1, -1])})
    assert ev3.satisfied is False


def test_unknown_atom_names_the_atom_and_its_span() -> None:
    from mitlnav.mitl.syntax import Span

    phi = Eventually(Interval(0, 1), Prop("Z", span=Span(7, 8, 1, 8)))
    with pytest.raises(SpecError) as e:
        robustness(phi, {"p": _sig([0, 1], [0, 0])})
    assert "'Z'" in str(e.value) and e.value.span.column == 8


def test_nested_robustness_value() -> None:
    """A hand-computed case: ρ(G[0,1] F[0,1] p)(0) on p = |t - 2| - 0.5 sampled at integers ... interpolated."""
    p = _sig([0, 1, 2, 3, 4], [1.5, 0.5, -0.5, 0.5, 1.5])
    atoms = {"p": p}
    # F[0,1] p (t) = max over [t, t+1]; on [0, 1] it is p(t) (decreasing) -> min over t of max(p(t), p(t+1))
    # at t = 1: max(0.5, -0.5) = 0.5; at t=0: 1.5; the inf over [0,1] of max(p(t), p(t+1)) = 0.5
    rho = robustness(Always(Interval(0, 1), Eventually(Interval(0, 1), Prop("p"))), atoms).at(0.0)
    assert rho == pytest.approx(0.5)
