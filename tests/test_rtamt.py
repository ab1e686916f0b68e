"""Cross-check of mitlnav's robustness against rtamt 0.4.10's dense-time offline monitor.

rtamt (``rtamt.StlDenseTimeSpecification``, ``rtamt/semantics/stl/dense_time/offline``) is correct — and
agrees with us to 1e-9 — on a restricted domain, and the random cross-check stays inside it:

* **Piecewise-constant signals.** rtamt reads samples ``[t_k, v_k]`` as a right-continuous step function
  (``intersection.py`` takes the min/max of the current samples and inserts no crossing points), not as the
  linear interpolation mitlnav uses for atoms (docs/semantics.md §1). We feed both the same steps: value ``v_k`` at
  ``t_k`` and on ``(t_k, t_{k+1})``.
* **Completion by holding the last value.** rtamt appends ``[inf, last value]`` to every signal
  (``intersection.py``, "Finitary interpretation"). mitlnav never does that by itself (docs/semantics.md §7);
  we reproduce it with the ``"given"`` completion and a tail equal to the last value.
* **Closed intervals only** (rtamt supports only ``[a, b]``, issue #53), unbounded ones from 0 only.
* **Dyadic times and bounds** (multiples of 1/4, exact in binary floating point). With decimal bounds
  rtamt computes window ends like ``3.0 - 1.2 = 1.8000000000000003`` and emits one-ulp slivers with
  wrong values that later windows stretch into whole intervals (see the regression test below).

Outside that domain the differences are rtamt's, each kept below as a concrete case whose right value
is established by an oracle written from the definitions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import formulas
from test_monitor import Oracle

from mitlnav.check import signals as sg
from mitlnav.check.monitor import evaluate, robustness
from mitlnav.mitl.syntax import Always, And, Eventually, Formula, Implies, Interval, Not, Or, Prop, Until

rtamt = pytest.importorskip("rtamt")


def rt_text(f: Formula) -> str:
    """The formula in rtamt's STL syntax, atoms as ``(p >= 0)``."""
    match f:
        case Prop(name):
            return f"({name} >= 0)"
        case Not(arg):
            return f"(not {rt_text(arg)})"
        case And(args):
            return "(" + " and ".join(rt_text(a) for a in args) + ")"
        case Or(args):
            return "(" + " or ".join(rt_text(a) for a in args) + ")"
        case Implies(lhs, rhs):
            return f"({rt_text(lhs)} implies {rt_text(rhs)})"
        case Eventually(itv, arg):
            return f"(eventually{_itv(itv)} {rt_text(arg)})"
        case Always(itv, arg):
            return f"(always{_itv(itv)} {rt_text(arg)})"
        case Until(lhs, itv, rhs):
            return f"({rt_text(lhs)} until{_itv(itv)} {rt_text(rhs)})"
    raise AssertionError(f)


def _itv(itv: Interval) -> str:
    if math.isinf(itv.hi):
        assert itv.lo == 0
        return ""
    return f"[{itv.lo!r},{itv.hi!r}]"


def rtamt_robustness(f: Formula, t: list[float], values: dict[str, list[float]]) -> list[list[float]]:
    spec = rtamt.StlDenseTimeSpecification()
    for name in values:
        spec.declare_var(name, "float")
    spec.spec = rt_text(f)
    spec.parse()
    return spec.evaluate(*[[name, [[a, b] for a, b in zip(t, v, strict=True)]] for name, v in values.items()])


def step_signal(t: list[float], v: list[float], tail: float | None) -> sg.Signal:
    """The right-continuous step function rtamt means by samples ``[t_k, v_k]``."""
    vals = np.array(v, dtype=float)
    return sg.Signal(np.array(t, dtype=float), vals, vals[:-1].copy(), vals[:-1].copy(), tail)


@st.composite
def closed_quarter_intervals(draw: st.DrawFn) -> Interval:
    if draw(st.integers(0, 5)) == 0:
        return Interval(0.0, math.inf)
    lo = draw(st.integers(0, 8)) / 4
    return Interval(lo, lo + draw(st.integers(1, 12)) / 4)


@st.composite
def step_traces(draw: st.DrawFn) -> tuple[list[float], dict[str, list[float]]]:
    ticks = draw(st.lists(st.integers(1, 40), min_size=2, max_size=9, unique=True))
    t = [0.0] + sorted(k / 4 for k in ticks)
    vals = {n: [float(draw(st.integers(-3, 3))) for _ in t] for n in ("p", "q")}
    return t, vals


@settings(deadline=None)
@given(
    phi=formulas(
        ("p", "q"),
        max_depth=3,
        max_leaves=5,
        ops=("not", "and", "or", "implies", "F", "G", "U"),
        interval_strategy=closed_quarter_intervals(),
    ),  # fmt: skip
    trace=step_traces(),
)
def test_robustness_equals_rtamt_dense_time(
    phi: Formula, trace: tuple[list[float], dict[str, list[float]]]
) -> None:
    """Random formulas and step signals: equal to 1e-9 at t = 0, at every rtamt breakpoint and in between."""
    t, vals = trace
    out = rtamt_robustness(phi, t, vals)
    atoms = {n: step_signal(t, v, v[-1]) for n, v in vals.items()}
    ours = robustness(phi, atoms, "given")
    assert out[0][0] == 0
    end = t[-1]
    for j, (ts, v) in enumerate(out):
        nxt = out[j + 1][0] if j + 1 < len(out) else end
        for s in (ts, (ts + min(nxt, end)) / 2):
            if s <= end:
                assert ours.at(s) == pytest.approx(v, abs=1e-9), (s, v)


def test_rtamt_decimal_bounds_sliver_is_wrong() -> None:
    """rtamt: a one-ulp sliver at t = 3.0 - 1.2 = 1.8000000000000003 gets the value -1, and always[0,1.1]
    stretches it to [0.7, 1.8). The true value is 1 on the whole of [0, 1.8]: at t = 0.85 every s in
    [0.85, 1.95] has a witness of q U[1.2,1.4] p (t' = s + 1.2 while s < 1.8, t' = 3.2 after), with q >= 1.

    The exact half-grid oracle (test_monitor.Oracle) on the same problem with time scaled by 10 (integer
    breakpoints and bounds, robustness is invariant under scaling time) gives 1, and so does mitlnav.
    """
    t = [0.0, 0.3, 0.4, 3.0, 3.2, 3.4, 6.4, 7.1]
    p = [0.0, 1.0, 1.0, -1.0, 1.0, 3.0, 1.0, -2.0]
    q = [3.0, 1.0, 2.0, 2.0, 1.0, 3.0, -3.0, -2.0]
    phi = Always(Interval(0, 1.1), Until(Prop("q"), Interval(1.2, 1.4), Prop("p")))
    out = rtamt_robustness(phi, t, {"p": p, "q": q})
    rt_at = [v for ts, v in out if ts <= 0.85][-1]
    assert rt_at == -1.0  # rtamt's (wrong) value on [0.7, 1.8)
    ours = robustness(phi, {"p": step_signal(t, p, p[-1]), "q": step_signal(t, q, q[-1])}, "given")
    assert ours.at(0.85) == 1.0
    # the oracle on the time-scaled problem: integer grid 0..71
    grid = [round(x * 10) for x in t]
    half: dict[str, np.ndarray] = {}
    for name, v in (("p", p), ("q", q)):
        h = np.empty(2 * 71 + 1)
        for k in range(71 + 1):
            j = max(i for i, g in enumerate(grid) if g <= k)
            h[2 * k] = v[j]
            if k < 71:
                h[2 * k + 1] = v[j]
        half[name] = h
    scaled = Always(Interval(0, 11), Until(Prop("q"), Interval(12, 14), Prop("p")))
    want, _ = Oracle(half).rob(scaled, "finite")
    assert want[17] == 1.0  # index 17 = time 8.5 on the scaled grid = 0.85 s
    assert float(np.min(want[:36])) == 1.0  # 1 everywhere on [0, 1.8) as well


def test_rtamt_holds_the_last_value_and_invents_a_witness() -> None:
    """rtamt pads every signal with its last value up to infinity (docs/semantics.md §7: never do that).

    G[0,5] p on a 2 s trace: rtamt reports a satisfied robustness 1; nothing is known about p on (2, 5], so
    mitlnav's verdict is undecided (finite-trace value 1, pessimistic -inf). F[3,4] p on the same trace:
    the window lies entirely after the trace, rtamt finds the invented witness p = 1 there; mitlnav's
    finite-trace value is -inf (empty window) and the verdict is again undecided.
    """
    t = [0.0, 1.0, 2.0]
    p = [2.0, 3.0, 1.0]
    phi = Always(Interval(0, 5), Prop("p"))
    assert rtamt_robustness(phi, t, {"p": p})[0] == [0, 1.0]
    ev = evaluate(phi, {"p": step_signal(t, p, None)})
    assert ev.satisfied is None and ev.low == -math.inf and ev.robustness == 1.0
    late = Eventually(Interval(3, 4), Prop("p"))
    assert rtamt_robustness(late, t, {"p": p})[0] == [0, 1.0]
    ev = evaluate(late, {"p": step_signal(t, p, None)})
    assert ev.satisfied is None and ev.robustness == -math.inf and (ev.low, ev.high) == (-math.inf, math.inf)


def test_rtamt_reads_samples_as_steps_not_linear_interpolation() -> None:
    """p sampled -1 at t=0 and 1 at t=2. rtamt's dense time holds -1 on [0, 2): F[0,0.5] p = -1 at 0.
    mitlnav interpolates atoms linearly in time (docs/semantics.md §1): p(0.5) = -0.5, so it gives -0.5.
    (Linear interpolation is often called "the Breach / rtamt convention"; for rtamt 0.4.10's dense-time
    monitor it is not.)
    """
    phi = Eventually(Interval(0, 0.5), Prop("p"))
    out = rtamt_robustness(phi, [0.0, 2.0], {"p": [-1.0, 1.0]})
    assert out[0] == [0, -1.0]
    ours = robustness(phi, {"p": sg.from_samples(np.array([0.0, 2.0]), np.array([-1.0, 1.0]))})
    assert ours.at(0.0) == -0.5
    # with the same (step) reading of the samples the two agree
    assert robustness(phi, {"p": step_signal([0.0, 2.0], [-1.0, 1.0], 1.0)}, "given").at(0.0) == -1.0


def test_rtamt_issue_210_is_the_strict_until_reading() -> None:
    """rtamt issue #210: ``(x < 0.5) until[0,1] (x >= 0.5)`` on a step 0 -> 1 at 0.5; rtamt gives -0.5 and the
    reporter expects +0.5. Under the paper's non-strict Until (Def. 3, docs/semantics.md §3) the left side must also
    hold at the witness t' = 0.5, where x < 0.5 is false: -0.5 is right, and mitlnav agrees with rtamt.
    (+0.5 is the strict reading, φ on [t, t').)"""
    t = [0.0, 0.5]
    lhs = [0.5, -0.5]  # robustness of x < 0.5 is 0.5 - x
    rhs = [-0.5, 0.5]  # robustness of x >= 0.5 is x - 0.5
    phi = Until(Prop("a"), Interval(0, 1), Prop("b"))
    out = rtamt_robustness(phi, t, {"a": lhs, "b": rhs})
    assert out[0] == [0, -0.5]
    atoms = {"a": step_signal(t, lhs, lhs[-1]), "b": step_signal(t, rhs, rhs[-1])}
    assert robustness(phi, atoms, "given").at(0.0) == -0.5
