"""Dormand–Prince 5(4) over arrays of states: scipy's ``RK45`` written out for many starts at once.

Responsibility: the tableau, the error and dense-output coefficients, the initial step selection
and the small row-wise helpers of the batch engine's integrator (:mod:`mitlnav.control.batch`),
and the location of an event on a step's dense output (:func:`locate`). Everything here mirrors
``scipy.integrate.RK45`` (tableau, error norm, step-size control with safety 0.9 and factors
0.2…10, 4th-order dense output) and ``solve_ivp``'s event location (``brentq`` to a few ulps), so
that the lockstep engine reproduces the reference's runs. numpy only.

Every reduction is written term by term in a fixed order (:func:`dot`, :func:`comb`), never through
BLAS: a row's floats then never depend on the other rows of the batch.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "C",
    "A",
    "B",
    "E",
    "P",
    "SAFETY",
    "MIN_FACTOR",
    "MAX_FACTOR",
    "EXPONENT",
    "dense",
    "dot",
    "rms",
    "comb",
    "initial_step",
    "locate",
]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: The nodes c, the stage matrix a (row s has s entries), the 5th-order weights b, the error weights e
#: (b − b̂, over the seven stages with the FSAL one) and the dense-output matrix P of scipy's RK45.
C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
A = [
    np.array([]),
    np.array([1 / 5]),
    np.array([3 / 40, 9 / 40]),
    np.array([44 / 45, -56 / 15, 32 / 9]),
    np.array([19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]),
    np.array([9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]),
]
B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)
#: Step-size control of scipy's RK: safety factor, the bounds of the factor, and −1/(order + 1).
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
EXPONENT = -1.0 / 5.0
_EPS = float(np.finfo(float).eps)


def dense(t_old: Array, h: Array, y_old: Array, Q: Array, t: Array) -> Array:
    """RK45's dense output y_old + h·Q·[s, s², s³, s⁴], s = (t − t_old)/h, per row."""
    s = (t - t_old) / h
    p = np.stack([s, s * s, s**3, s**4], axis=1)
    acc = Q[:, :, 0] * s[:, None]
    for j in range(1, 4):
        acc = acc + Q[:, :, j] * p[:, j : j + 1]
    return y_old + h[:, None] * acc


def dot(a: Array, b: Array) -> Array:
    """Σⱼ aⱼbⱼ over the last axis, term by term in a fixed order (so a row's value never depends on
    the other rows of the batch, as BLAS or einsum kernels may)."""
    acc = a[..., 0] * b[..., 0]
    for j in range(1, a.shape[-1]):
        acc = acc + a[..., j] * b[..., j]
    return acc


def rms(v: Array) -> Array:
    """scipy's ``norm(v)/√n`` per row (the RMS norm of the step-size control)."""
    out: Array = np.sqrt(dot(v, v) / v.shape[-1])
    return out


def comb(coef: Array, K: Array) -> Array:
    """Σₛ coef[s]·K[s] over the stages with a non-zero coefficient, in stage order."""
    acc: Array | None = None
    for j, c in enumerate(coef.tolist()):
        if c != 0.0:
            acc = c * K[j] if acc is None else acc + c * K[j]
    assert acc is not None
    return acc


def initial_step(
    y: Array,
    f0: Array,
    span: Array,
    rtol: float,
    atol: float,
    max_step: float,
    rhs_at: Callable[[Array, Array], Array],
) -> Array:
    """scipy's ``select_initial_step`` per row: an explicit Euler probe of length h0, then the step that
    keeps the local error of order 5 near 0.01 (``rhs_at(h0, y1)`` evaluates f at t + h0)."""
    scale = atol + np.abs(y) * rtol
    d0 = rms(y / scale)
    d1 = rms(f0 / scale)
    small = (d0 < 1e-5) | (d1 < 1e-5)
    with np.errstate(divide="ignore", invalid="ignore"):
        h0 = np.where(small, 1e-6, 0.01 * d0 / np.where(small, 1.0, d1))
    h0 = np.minimum(h0, span)
    y1 = y + h0[:, None] * f0
    f1 = rhs_at(h0, y1)
    d2 = rms((f1 - f0) / scale) / h0
    tiny = (d1 <= 1e-15) & (d2 <= 1e-15)
    with np.errstate(divide="ignore"):
        h1 = np.where(tiny, np.maximum(1e-6, h0 * 1e-3), (0.01 / np.maximum(d1, d2)) ** (1.0 / 5.0))
    out: Array = np.minimum.reduce([100 * h0, h1, span, np.full(y.shape[0], max_step)])
    return out


def locate(
    g: Callable[[IntArray, Array, Array], Array],
    idx: IntArray,
    t_old: Array,
    t_new: Array,
    y_old: Array,
    Q: Array,
    h: Array,
    ga: Array,
    gb: Array,
) -> Array:
    """Roots of g(idx, t, y(t)) on [t_old, t_new] per row, bracketed by a sign change, to a few ulps
    (``solve_ivp`` uses ``brentq`` with xtol = rtol = 4ε): Illinois steps, every fourth a bisection.
    ``g`` receives the state on the dense output (the caller maps it to the point the event watches)."""
    a, b, ga, gb = t_old.copy(), t_new.copy(), ga.copy(), gb.copy()
    side = np.zeros(a.size, dtype=np.int64)
    root = np.where(ga == 0.0, a, np.where(gb == 0.0, b, np.nan))
    open_ = np.isnan(root)
    for it in range(400):
        o = np.flatnonzero(open_)
        if o.size == 0:
            break
        tol = 4 * _EPS * np.maximum(np.abs(a[o]), np.abs(b[o])) + 4 * _EPS
        conv = (b[o] - a[o]) <= tol
        if conv.any():
            oc = o[conv]
            root[oc] = np.where(np.abs(ga[oc]) < np.abs(gb[oc]), a[oc], b[oc])
            open_[oc] = False
            o = o[~conv]
            if o.size == 0:
                break
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            c = (a[o] * gb[o] - b[o] * ga[o]) / (gb[o] - ga[o])
        bad = ~np.isfinite(c) | (c <= a[o]) | (c >= b[o])
        if it % 4 == 3:
            bad[:] = True
        c = np.where(bad, 0.5 * (a[o] + b[o]), c)
        gc = g(idx[o], c, dense(t_old[o], h[o], y_old[o], Q[o], c))
        zero = gc == 0.0
        root[o[zero]] = c[zero]
        open_[o[zero]] = False
        same_a = (np.sign(gc) == np.sign(ga[o])) & ~zero
        other = ~same_a & ~zero
        ia, ib = o[same_a], o[other]
        gb[ia] = np.where(side[ia] == 1, gb[ia] * 0.5, gb[ia])
        a[ia], ga[ia], side[ia] = c[same_a], gc[same_a], 1
        ga[ib] = np.where(side[ib] == -1, ga[ib] * 0.5, ga[ib])
        b[ib], gb[ib], side[ib] = c[other], gc[other], -1
    root[open_] = 0.5 * (a[open_] + b[open_])
    return root
