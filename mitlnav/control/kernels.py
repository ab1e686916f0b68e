"""Compiled field kernel for the batch engine: the sum of a mode's terms, row by row, with numba.

Responsibility: one function, :func:`field_rows`, that evaluates u = u_γ (eq. 15) + u_ψ (the
Section V task laws) + Σu_β (eqs. 29–32) for many starts, each in its own mode with its own phase
parameters, from the batch engine's tables (:mod:`mitlnav.control.batch`). It is the arithmetic of
:func:`mitlnav.control.fields.attract_batch`, :func:`~mitlnav.control.fields.circle_batch`,
:func:`~mitlnav.control.fields.converge_batch` and :func:`~mitlnav.control.fields.repel_pairs`
written as scalar loops (tests check they agree), so that a right-hand-side evaluation of a
whole batch is one call instead of some hundred numpy operations, and only the (start, set) pairs
whose δ-shell holds the start cost more than a distance.

Only this module imports ``numba``. ``available()`` says whether it could be loaded; the engine
falls back to the numpy path otherwise.
"""

from __future__ import annotations

import importlib.util
import math
from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np

from mitlnav.control import rk45

__all__ = ["available", "field_rows", "step_rows", "StepCode", "Watch"]

_HAVE_NUMBA = importlib.util.find_spec("numba") is not None  # looked up, not imported (start-up)

_XI_MAX = 1.0 - 1e-12
_D_FLOOR = 1e-12


def available() -> bool:
    """True when numba loaded (the compiled kernel is used)."""
    return _HAVE_NUMBA


def _attract_row(i: int, t: float, x: Any, out: Any, e: Any, tb: Any) -> None:
    """Adds u_γ (eq. 15) of start i, with its phase (ρ0, ρ∞, l, the gain k and, under max_speed, the
    speed-limited funnel's v and t1: ``k_v_t1[i] = (k, v, t1)``), to ``out``."""
    n = x.shape[0]
    ee = 0.0
    for c in range(n):
        e[c] = x[c] - tb.att_c[i, c]
        ee += e[c] * e[c]
    s = t - tb.t0[i]
    rho0, rho_inf, lam = tb.rho0[i], tb.rho_inf[i], tb.lam[i]
    lin_v, lin_t1 = tb.k_v_t1[i, 1], tb.k_v_t1[i, 2]
    if lin_t1 > 0.0:  # the speed-limited funnel (PhaseParameters.gain_terms)
        if s < lin_t1:
            root = math.sqrt(rho0) - lin_v * s
            rho = root * root
            half_alpha = lin_v / root
        else:
            root = math.sqrt(rho0) - lin_v * lin_t1
            decay = (root * root - rho_inf) * math.exp(-lam * (s - lin_t1))
            rho = decay + rho_inf
            half_alpha = 0.5 * lam * decay / rho
    else:
        decay = (rho0 - rho_inf) * math.exp(-lam * s)
        rho = decay + rho_inf
        half_alpha = 0.5 * lam * decay / rho
    xi = min(ee / rho, _XI_MAX)
    g = tb.k_v_t1[i, 0] * -math.log1p(-xi) + half_alpha
    for c in range(n):
        out[c] -= g * e[c]


def _task_row(i: int, qi: int, x: Any, out: Any, e: Any, tb: Any) -> None:
    """Adds the Section V task law of mode qi (circle, task A; finite-time convergence, task B) to ``out``."""
    n = x.shape[0]
    code = tb.task_code[qi]
    if code == 1:  # circle
        a = 0.0
        b = 0.0
        for c in range(n):
            e[c] = x[c] - tb.task_c[qi, c]
            a += e[c] * tb.u1[i, c]
            b += e[c] * tb.u2[i, c]
        rho_c = math.hypot(a, b)
        for c in range(n):
            in_plane = a * tb.u1[i, c] + b * tb.u2[i, c]
            oop = -1.0 * (e[c] - in_plane)
            if rho_c > 0.0:
                tangent = tb.sign[qi] * (b * tb.u1[i, c] - a * tb.u2[i, c]) / rho_c
                radial = -1.0 * ((rho_c - tb.circ_r[i]) / rho_c) * in_plane
                out[c] += tb.speed[qi] * tangent + radial + oop
            else:
                out[c] += oop
    elif code == 2:  # finite-time convergence
        ee = 0.0
        for c in range(n):
            e[c] = x[c] - tb.task_c[qi, c]
            ee += e[c] * e[c]
        s = tb.conv_gain[qi] / math.sqrt(max(math.sqrt(ee), 1e-4))
        for c in range(n):
            out[c] -= s * e[c]


def _side_row(i: int, j: int, n: int, q_norm: float, e_hat: Any, side: Any, tb: Any) -> None:
    """The unit direction of (x − x_d)^⊥ for set j (eq. 29, :func:`~mitlnav.control.fields.repel_pairs`):
    ``side`` holds v = (I − êêᵀ)(x − pᵢ) on entry; on the ray Mᵢ (v at rounding level) the fixed one
    (+90° in 2-D, the projected nᵢ in n > 2), else v̂; re-orthogonalised to ê."""
    v_len2 = 0.0
    for c in range(n):
        v_len2 += side[c] * side[c]
    v_len = math.sqrt(v_len2)
    if v_len <= 1e-9 * q_norm:
        if n == 2:
            side[0] = -e_hat[1]
            side[1] = e_hat[0]
        else:
            ne = 0.0
            for c in range(n):
                ne += tb.normal[i, j, c] * e_hat[c]
            nl2 = 0.0
            for c in range(n):
                side[c] = tb.normal[i, j, c] - ne * e_hat[c]
                nl2 += side[c] * side[c]
            nl = math.sqrt(nl2)
            for c in range(n):
                side[c] = side[c] / nl if nl > 0.0 else 0.0
    else:
        for c in range(n):
            side[c] /= v_len
    se = 0.0
    for c in range(n):
        se += side[c] * e_hat[c]
    sl2 = 0.0
    for c in range(n):
        side[c] -= se * e_hat[c]
        sl2 += side[c] * side[c]
    sl = math.sqrt(sl2)
    for c in range(n):
        side[c] = side[c] / sl if sl > 0.0 else 0.0


def _repel_row(i: int, qi: int, x: Any, out: Any, sc: Any, tb: Any) -> None:
    """Adds u_β (eqs. 28–32) of start i over the sets mode qi avoids whose δ-shell holds x, to ``out``."""
    n = x.shape[0]
    m = tb.field_r.shape[0]
    e, e_hat, q, grad, side = sc[0], sc[1], sc[2], sc[3], sc[4]
    for j in range(m):
        if not tb.avoid[qi, j]:
            continue
        qq = 0.0
        for c in range(n):
            q[c] = x[c] - tb.all_c[j, c]
            qq += q[c] * q[c]
        r2 = tb.field_r[j] * tb.field_r[j]
        d = qq - r2
        shell = tb.shell[i, j]
        if not d < shell:
            continue
        ee = 0.0
        qe = 0.0
        for c in range(n):
            e[c] = x[c] - tb.goal[i, c]
            ee += e[c] * e[c]
            qe += q[c] * e[c]
        at_goal = ee == 0.0
        lam_ = 1.0 if at_goal else min(max(qe / ee, 0.0), 1.0)
        e_norm = math.sqrt(ee)
        for c in range(n):
            e_hat[c] = e[c] if at_goal else e[c] / e_norm
            grad[c] = 2.0 * (1.0 - lam_) * (q[c] - lam_ * e[c])
        if 0.0 < lam_ < 1.0:
            ge = 0.0
            for c in range(n):
                ge += grad[c] * e_hat[c]
            for c in range(n):
                grad[c] -= ge * e_hat[c]
        sv = min(max(d / shell, 0.0), 1.0)
        gain = (2.0 * sv**3 - 3.0 * sv**2 + 1.0) / max(d, _D_FLOOR * r2)
        ww = 0.0
        qw = 0.0
        for c in range(n):
            w = tb.all_c[j, c] - tb.goal[i, c]
            ww += w * w
            qw += q[c] * w
        q_norm = math.sqrt(qq)
        denom = q_norm * math.sqrt(ww)
        cos = qw / denom if denom > 0.0 else -1.0
        q_e = 0.0
        for c in range(n):
            q_e += q[c] * e_hat[c]
        for c in range(n):
            side[c] = q[c] - q_e * e_hat[c]
        _side_row_c(i, j, n, q_norm, e_hat, side, tb)
        weight = 1.0 if cos > 1.0 - tb.ray_tol else 0.0
        if tb.band:
            ang = math.acos(min(max(cos, -1.0), 1.0)) / tb.band_angle
            if abs(ang) < 1.0:
                weight += (1.0 - ang * ang) ** 2
        along = 0.0
        for c in range(n):
            grad[c] += weight * e_norm * side[c]
            along += grad[c] * e_hat[c]
        if along > 0.0:
            for c in range(n):
                grad[c] -= along * e_hat[c]
        for c in range(n):
            out[c] += gain * grad[c]


def _field_row(i: int, qi: int, t: float, x: Any, out: Any, sc: Any, tb: Any) -> None:
    """u at one state ``x`` (n,) of start ``i`` in mode ``qi``, written into ``out`` (n,): u_γ (eq. 15) +
    the task law (Section V) + Σu_β (eqs. 29–32), the terms the mode has (``tb``: :class:`FieldTables`)."""
    for c in range(x.shape[0]):
        out[c] = 0.0
    if tb.has_att[qi]:
        _attract_row_c(i, t, x, out, sc[0], tb)
    _task_row_c(i, qi, x, out, sc[0], tb)
    _repel_row_c(i, qi, x, out, sc, tb)


def _jit(fn: Any, inline: bool = False) -> Any:
    """Compile ``fn`` once (cached on disk) without numba's reference counting (``_nrt=False``).

    With it, every array handed to a function costs an atomic increment and decrement of its
    reference count per call: the field takes some twenty table arrays and is called six times per
    step and row, which made three quarters of an evaluation (about 300 of 400 ns on the paper world).
    No kernel allocates (the scratch arrays come from the Python wrappers below), so none needs it.
    ``_nrt`` is not in numba's documented options: should a release drop it, the kernel compiles
    with reference counting (slower, the same results).
    """
    from numba import njit

    options: dict[str, Any] = {"cache": True, "nogil": True, "inline": "always" if inline else "never"}
    options["_nrt"] = False  # a numba option its type stubs do not list
    try:
        return njit(**options)(fn)
    except (KeyError, TypeError):  # pragma: no cover - a numba without the option
        del options["_nrt"]
        return njit(**options)(fn)


#: The compiled kernels, built on first use (numba is imported then, not when the engine is loaded:
#: a single start's run, on the numpy path, never pays for it).
_COMPILED: dict[str, Any] = {}


def _compile() -> dict[str, Any]:
    """numba's dispatchers of the kernels, in dependency order (each body names the ones before it as
    module globals, which numba reads when it compiles)."""
    if not _COMPILED:
        g = globals()
        for name, inline in (
            ("_attract_row", True),
            ("_task_row", True),
            ("_side_row", True),
            ("_repel_row", True),
            ("_field_row", True),
            ("_field_rows", False),
            ("_tick", True),
            ("_stage_state", True),
            ("_stages", True),
            ("_error_norm", True),
            ("_step_rows", False),
        ):
            g[f"{name}_c"] = _COMPILED[name] = _jit(g[name], inline=inline)
    return _COMPILED


# until compiled, the kernels' names are the plain functions (the numpy path never calls them)
_attract_row_c: Any = None
_task_row_c: Any = None
_side_row_c: Any = None
_repel_row_c: Any = None
_field_row_c: Any = None
_field_rows_c: Any = None
_tick_c: Any = None
_stage_state_c: Any = None
_stages_c: Any = None
_error_norm_c: Any = None
_step_rows_c: Any = None


def _field_rows(idx: Any, qs: Any, t: Any, x: Any, out: Any, tb: Any, sc: Any) -> None:
    for r in range(x.shape[0]):
        _field_row_c(idx[r], qs[r], t[r], x[r], out[r], sc, tb)


def field_rows(idx: Any, qs: Any, t: Any, x: Any, out: Any, tb: Any) -> None:
    """u at the states ``x`` (rows, n) of the starts ``idx`` in the modes ``qs`` at times ``t``, into ``out``."""
    _compile()["_field_rows"](idx, qs, t, x, out, tb, np.empty((5, x.shape[1])))


# Dormand–Prince 5(4): the tables of :mod:`mitlnav.control.rk45` (the stage matrix padded square)
_C = rk45.C
_A = np.array([np.pad(row, (0, 5 - row.size)) for row in rk45.A])
_B = rk45.B
_E = rk45.E


class StepCode(IntEnum):
    """How :func:`step_rows` ended a row: ``ACCEPTED`` (t_new, y_new, f_new, the stages K and the next
    h_abs are set), ``STALLED`` (the watchdog saw no progress), ``BUDGET`` (the evaluation budget ran
    out; ``bad_x`` is the state of that evaluation), ``TOO_SMALL`` (the step fell below the spacing of
    floats), ``NONFINITE`` (a non-finite field value)."""

    ACCEPTED = 0
    STALLED = 1
    BUDGET = 2
    TOO_SMALL = 3
    NONFINITE = 4


class Watch(NamedTuple):
    """The per-start stall watchdog of the batch engine: evaluations, the latest time evaluated, the
    last checkpoint (time, evaluations), the budget, and the earliest time evaluated since the
    checkpoint (progress is measured on it: RK45's first-step probe may evaluate at a mode's end)."""

    evals: Any
    t_max: Any
    ck_t: Any
    ck_evals: Any
    max_evals: int
    t_low: Any


def _tick(i: int, ts: float, w: Any) -> int:
    """The stall watchdog of one evaluation: 0 fine, ``STALLED`` (no progress: 4 000 evaluations that
    advanced time by less than 1 ms) or ``BUDGET`` (the evaluation budget exhausted)."""
    w.evals[i] += 1
    if ts > w.t_max[i]:
        w.t_max[i] = ts
    if ts < w.t_low[i]:
        w.t_low[i] = ts
    if w.evals[i] - w.ck_evals[i] >= 4000:
        if w.t_low[i] - w.ck_t[i] < 1e-3:
            return 1
        w.ck_t[i] = w.t_low[i]
        w.ck_evals[i] = w.evals[i]
        w.t_low[i] = np.inf
    if w.evals[i] > w.max_evals:
        return 2
    return 0


def _stage_state(r: int, s_: int, h: float, y: Any, K: Any, ys: Any) -> None:
    """The state of stage s_ (1 … 5) of row r, or with s_ = 6 the new state (the 5th-order weights b)."""
    n = ys.shape[0]
    for c in range(n):
        acc = 0.0
        first = True
        for j in range(s_):
            a = _A[s_, j] if s_ < 6 else _B[j]
            if a != 0.0:
                if first:
                    acc = a * K[r, j, c]
                    first = False
                else:
                    acc = acc + a * K[r, j, c]
        ys[c] = y[r, c] + acc * h if s_ < 6 else y[r, c] + h * acc


def _stages(
    r: int,
    i: int,
    qi: int,
    tr: float,
    h: float,
    y: Any,
    K: Any,
    y_new: Any,
    bad_x: Any,
    w: Any,
    tb: Any,
    scratch: Any,
) -> int:
    """The six new stages of one attempt of row r (K[r, 1…6]; y_new[r] the candidate state); 0, or the
    :class:`StepCode` that stopped it (``bad_x[r]`` is then the state evaluated)."""
    n = y.shape[1]
    ys, out, sc = scratch[0], scratch[1], scratch[2:]
    for s_ in range(1, 7):
        ts = tr + _C[s_] * h if s_ < 6 else tr + h
        _stage_state_c(r, s_, h, y, K, ys)
        if s_ == 6:
            for c in range(n):
                y_new[r, c] = ys[c]
        stop: int = _tick_c(i, ts, w)
        if stop == 0:
            _field_row_c(i, qi, ts, ys, out, sc, tb)
            for c in range(n):
                if not np.isfinite(out[c]):
                    stop = 4
                K[r, s_, c] = out[c]
        if stop:
            for c in range(n):
                bad_x[r, c] = ys[c]
            return stop
    return 0


def _error_norm(r: int, h: float, y: Any, y_new: Any, K: Any, rtol: float, atol: float) -> float:
    """scipy's RMS norm of the embedded error estimate h·Σ eⱼKⱼ, scaled by atol + rtol·max(|y|, |y_new|)."""
    n = y.shape[1]
    err2 = 0.0
    for c in range(n):
        acc = 0.0
        first = True
        for j in range(7):
            ej = _E[j]
            if ej != 0.0:
                if first:
                    acc = ej * K[r, j, c]
                    first = False
                else:
                    acc = acc + ej * K[r, j, c]
        scale = atol + max(abs(y[r, c]), abs(y_new[r, c])) * rtol
        v = acc * h / scale
        err2 += v * v
    return math.sqrt(err2 / n)


def _step_rows(
    idx: Any,
    qs: Any,
    t: Any,
    y: Any,
    f: Any,
    h_abs: Any,
    t_bound: Any,
    max_step: float,
    rtol: float,
    atol: float,
    w: Any,
    tb: Any,
    code: Any,
    t_new: Any,
    y_new: Any,
    f_new: Any,
    K: Any,
    bad_x: Any,
    scratch: Any,
) -> None:
    """One accepted RK45 step per row (retrying rejected attempts), as scipy's ``RK45._step_impl``:
    the step clipped to [10 ulp, max_step] and to the row's time bound, accepted when the error norm
    is below 1, the next step grown or shrunk by 0.9·err^(−1/5) within 0.2…10 (no growth right after
    a rejection). ``code[r]`` is the row's :class:`StepCode`; ``w`` the :class:`Watch`, ``tb`` the
    field's tables; ``scratch`` (7, n): work arrays (the stage state, the field value and its five)."""
    rows, n = y.shape
    for r in range(rows):
        i = idx[r]
        tr = t[r]
        min_step = 10.0 * abs(np.nextafter(tr, np.inf) - tr)
        ha = min(max(h_abs[r], min_step), max_step)
        rejected = False
        code[r] = -1
        while code[r] < 0:
            if ha < min_step:
                code[r] = 3
                break
            tn = min(tr + ha, t_bound[r])
            h = tn - tr
            ha = abs(h)
            for c in range(n):
                K[r, 0, c] = f[r, c]
            stop = _stages_c(r, i, qs[r], tr, h, y, K, y_new, bad_x, w, tb, scratch)
            if stop:
                code[r] = stop
                break
            err_norm = _error_norm_c(r, h, y, y_new, K, rtol, atol)
            if err_norm < 1.0:
                factor = 10.0 if err_norm == 0.0 else min(10.0, 0.9 * err_norm**-0.2)
                if rejected:
                    factor = min(1.0, factor)
                ha *= factor
                code[r] = 0
                t_new[r] = tn
                for c in range(n):
                    f_new[r, c] = K[r, 6, c]
            else:
                ha *= max(0.2, 0.9 * err_norm**-0.2)
                rejected = True
        h_abs[r] = ha


def step_rows(
    idx: Any,
    qs: Any,
    t: Any,
    y: Any,
    f: Any,
    h_abs: Any,
    t_bound: Any,
    max_step: float,
    rtol: float,
    atol: float,
    watch: Watch,
    tb: Any,
    code: Any,
    t_new: Any,
    y_new: Any,
    f_new: Any,
    K: Any,
    bad_x: Any,
) -> None:
    """:func:`_step_rows` with its scratch arrays (7, n)."""
    _compile()["_step_rows"](
        idx,
        qs,
        t,
        y,
        f,
        h_abs,
        t_bound,
        max_step,
        rtol,
        atol,
        watch,
        tb,
        code,
        t_new,
        y_new,
        f_new,
        K,
        bad_x,
        np.empty((7, y.shape[1])),
    )
