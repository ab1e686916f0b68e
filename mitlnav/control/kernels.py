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

import math
from typing import Any

import numpy as np

__all__ = ["available", "field_rows"]

try:  # pragma: no branch - numba is a dependency; the fallback keeps the engine usable without it
    from numba import njit

    _HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    _HAVE_NUMBA = False

_XI_MAX = 1.0 - 1e-12
_D_FLOOR = 1e-12


def available() -> bool:
    """True when numba loaded (the compiled kernel is used)."""
    return _HAVE_NUMBA


def _field_row(
    i: int,
    qi: int,
    t: float,
    x: Any,
    out: Any,
    sc: Any,
    has_att: Any,
    att_c: Any,
    rho0: Any,
    rho_inf: Any,
    lam: Any,
    t0: Any,
    k_v_t1: Any,
    task_code: Any,
    task_c: Any,
    speed: Any,
    sign: Any,
    conv_gain: Any,
    circ_r: Any,
    u1: Any,
    u2: Any,
    avoid: Any,
    shell: Any,
    normal: Any,
    goal: Any,
    all_c: Any,
    all_r: Any,
    band: bool,
    band_angle: float,
    ray_tol: float,
) -> None:
    """u at one state ``x`` (n,) of start ``i`` in mode ``qi``, written into ``out`` (n,)."""
    n = x.shape[0]
    m = all_r.shape[0]
    e, e_hat, q, grad, side = sc[0], sc[1], sc[2], sc[3], sc[4]
    if True:
        for c in range(n):
            out[c] = 0.0
        # u_γ (eq. 15) with this start's phase (ρ0, ρ∞, l, the gain k and, under max_speed, the
        # speed-limited funnel's v and t1: k_v_t1[i] = (k, v, t1))
        if has_att[qi]:
            ee = 0.0
            for c in range(n):
                e[c] = x[c] - att_c[qi, c]
                ee += e[c] * e[c]
            s = t - t0[i]
            lin_v, lin_t1 = k_v_t1[i, 1], k_v_t1[i, 2]
            if lin_t1 > 0.0:  # the speed-limited funnel (PhaseParameters.gain_terms)
                if s < lin_t1:
                    root = math.sqrt(rho0[i]) - lin_v * s
                    rho = root * root
                    half_alpha = lin_v / root
                else:
                    root = math.sqrt(rho0[i]) - lin_v * lin_t1
                    decay = (root * root - rho_inf[i]) * math.exp(-lam[i] * (s - lin_t1))
                    rho = decay + rho_inf[i]
                    half_alpha = 0.5 * lam[i] * decay / rho
            else:
                decay = (rho0[i] - rho_inf[i]) * math.exp(-lam[i] * s)
                rho = decay + rho_inf[i]
                half_alpha = 0.5 * lam[i] * decay / rho
            xi = min(ee / rho, _XI_MAX)
            g = k_v_t1[i, 0] * -math.log1p(-xi) + half_alpha
            for c in range(n):
                out[c] -= g * e[c]
        code = task_code[qi]
        if code == 1:  # circle (Section V, task A)
            a = 0.0
            b = 0.0
            for c in range(n):
                e[c] = x[c] - task_c[qi, c]
                a += e[c] * u1[i, c]
                b += e[c] * u2[i, c]
            rho_c = math.hypot(a, b)
            for c in range(n):
                in_plane = a * u1[i, c] + b * u2[i, c]
                oop = -1.0 * (e[c] - in_plane)
                if rho_c > 0.0:
                    tangent = sign[qi] * (b * u1[i, c] - a * u2[i, c]) / rho_c
                    radial = -1.0 * ((rho_c - circ_r[i]) / rho_c) * in_plane
                    out[c] += speed[qi] * tangent + radial + oop
                else:
                    out[c] += oop
        elif code == 2:  # finite-time convergence (Section V, task B)
            ee = 0.0
            for c in range(n):
                e[c] = x[c] - task_c[qi, c]
                ee += e[c] * e[c]
            s = conv_gain[qi] / math.sqrt(max(math.sqrt(ee), 1e-4))
            for c in range(n):
                out[c] -= s * e[c]
        # u_β (eqs. 28–32) over the avoided sets whose δ-shell holds x
        for j in range(m):
            if not avoid[qi, j]:
                continue
            qq = 0.0
            for c in range(n):
                q[c] = x[c] - all_c[j, c]
                qq += q[c] * q[c]
            r2 = all_r[j] * all_r[j]
            d = qq - r2
            if not d < shell[qi, j]:
                continue
            ee = 0.0
            qe = 0.0
            for c in range(n):
                e[c] = x[c] - goal[qi, c]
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
            sv = min(max(d / shell[qi, j], 0.0), 1.0)
            gain = (2.0 * sv**3 - 3.0 * sv**2 + 1.0) / max(d, _D_FLOOR * r2)
            ww = 0.0
            qw = 0.0
            for c in range(n):
                w = all_c[j, c] - goal[qi, c]
                ww += w * w
                qw += q[c] * w
            q_norm = math.sqrt(qq)
            denom = q_norm * math.sqrt(ww)
            cos = qw / denom if denom > 0.0 else -1.0
            q_e = 0.0
            for c in range(n):
                q_e += q[c] * e_hat[c]
            v_len2 = 0.0
            for c in range(n):
                side[c] = q[c] - q_e * e_hat[c]
                v_len2 += side[c] * side[c]
            v_len = math.sqrt(v_len2)
            if v_len <= 1e-9 * q_norm:
                if n == 2:
                    side[0] = -e_hat[1]
                    side[1] = e_hat[0]
                else:
                    ne = 0.0
                    for c in range(n):
                        ne += normal[qi, j, c] * e_hat[c]
                    nl2 = 0.0
                    for c in range(n):
                        side[c] = normal[qi, j, c] - ne * e_hat[c]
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
            weight = 1.0 if cos > 1.0 - ray_tol else 0.0
            if band:
                ang = math.acos(min(max(cos, -1.0), 1.0)) / band_angle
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


def _jit(fn: Any, inline: bool = False) -> Any:
    """Compile ``fn`` once (cached on disk) without numba's reference counting (``_nrt=False``).

    With it, every array handed to a function costs an atomic increment and decrement of its
    reference count per call: the field takes some twenty table arrays and is called six times per
    step and row, which made three quarters of an evaluation (about 300 of 400 ns on the paper world).
    No kernel allocates (the scratch arrays come from the Python wrappers below), so none needs it.
    """
    if not _HAVE_NUMBA:
        return fn
    options: dict[str, Any] = {"cache": True, "nogil": True, "inline": "always" if inline else "never"}
    options["_nrt"] = False  # a numba option its type stubs do not list
    return njit(**options)(fn)


_field_row_c = _jit(_field_row, inline=True)


def _field_tb(i: int, qi: int, t: float, x: Any, out: Any, sc: Any, tb: Any) -> None:
    _field_row_c(
        i,
        qi,
        t,
        x,
        out,
        sc,
        tb[0],
        tb[1],
        tb[2],
        tb[3],
        tb[4],
        tb[5],
        tb[6],
        tb[7],
        tb[8],
        tb[9],
        tb[10],
        tb[11],
        tb[12],
        tb[13],
        tb[14],
        tb[15],
        tb[16],
        tb[17],
        tb[18],
        tb[19],
        tb[20],
        tb[21],
        tb[22],
        tb[23],
    )


_field_tb_c = _jit(_field_tb, inline=True)


def _field_rows(idx: Any, qs: Any, t: Any, x: Any, out: Any, tb: Any, sc: Any) -> None:
    for r in range(x.shape[0]):
        _field_tb_c(idx[r], qs[r], t[r], x[r], out[r], sc, tb)


_field_rows_c = _jit(_field_rows)


def field_rows(idx: Any, qs: Any, t: Any, x: Any, out: Any, tb: Any) -> None:
    """u at the states ``x`` (rows, n) of the starts ``idx`` in the modes ``qs`` at times ``t``, into ``out``."""
    _field_rows_c(idx, qs, t, x, out, tb, np.empty((5, x.shape[1])))


# Dormand–Prince 5(4), as scipy's RK45 (the engine's module holds the same tables for numpy)
_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
_A = np.array(
    [
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])


def _tick(i: int, ts: float, evals: Any, t_max: Any, ck_t: Any, ck_evals: Any, max_evals: int) -> int:
    """The stall watchdog of one evaluation: 0 fine, 1 stalled (no progress), 2 budget exhausted."""
    evals[i] += 1
    if ts > t_max[i]:
        t_max[i] = ts
    if evals[i] - ck_evals[i] >= 4000:
        if t_max[i] - ck_t[i] < 1e-3:
            return 1
        ck_t[i] = t_max[i]
        ck_evals[i] = evals[i]
    if evals[i] > max_evals:
        return 2
    return 0


_tick_c = _jit(_tick, inline=True)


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
    evals: Any,
    t_max: Any,
    ck_t: Any,
    ck_evals: Any,
    max_evals: int,
    tb: Any,
    code: Any,
    t_new: Any,
    y_new: Any,
    f_new: Any,
    K: Any,
    bad_x: Any,
    scratch: Any,
) -> None:
    """One accepted RK45 step per row (retrying rejected attempts), as scipy's ``RK45._step_impl``.

    ``code[r]``: 0 accepted (t_new, y_new, f_new, the stages K (rows, 7, n), the next h_abs), 1 the
    watchdog saw no progress, 2 the evaluation budget ran out (``bad_x`` is the state of that
    evaluation), 3 the step fell below the spacing of floats, 4 a non-finite field value.
    ``scratch`` (7, n): work arrays (the stage state, the field value and the field's own five).
    """
    rows, n = y.shape
    ys, out, sc = scratch[0], scratch[1], scratch[2:]
    for r in range(rows):
        i = idx[r]
        qi = qs[r]
        tr = t[r]
        min_step = 10.0 * abs(np.nextafter(tr, np.inf) - tr)
        ha = h_abs[r]
        if ha > max_step:
            ha = max_step
        elif ha < min_step:
            ha = min_step
        rejected = False
        code[r] = -1
        while code[r] < 0:
            if ha < min_step:
                code[r] = 3
                break
            tn = tr + ha
            if tn > t_bound[r]:
                tn = t_bound[r]
            h = tn - tr
            ha = abs(h)
            for c in range(n):
                K[r, 0, c] = f[r, c]
            stop = 0
            for s_ in range(1, 7):
                if s_ < 6:
                    ts = tr + _C[s_] * h
                    for c in range(n):
                        acc = 0.0
                        first = True
                        for j in range(s_):
                            a = _A[s_, j]
                            if a != 0.0:
                                if first:
                                    acc = a * K[r, j, c]
                                    first = False
                                else:
                                    acc = acc + a * K[r, j, c]
                        ys[c] = y[r, c] + acc * h
                else:
                    ts = tr + h
                    for c in range(n):
                        acc = 0.0
                        first = True
                        for j in range(6):
                            b = _B[j]
                            if b != 0.0:
                                if first:
                                    acc = b * K[r, j, c]
                                    first = False
                                else:
                                    acc = acc + b * K[r, j, c]
                        ys[c] = y[r, c] + h * acc
                        y_new[r, c] = ys[c]
                stop = _tick_c(i, ts, evals, t_max, ck_t, ck_evals, max_evals)
                if stop:
                    for c in range(n):
                        bad_x[r, c] = ys[c]
                    break
                _field_tb_c(i, qi, ts, ys, out, sc, tb)
                for c in range(n):
                    if not np.isfinite(out[c]):
                        stop = 4
                    K[r, s_, c] = out[c]
                if stop:
                    for c in range(n):
                        bad_x[r, c] = ys[c]
                    break
            if stop:
                code[r] = stop
                break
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
            err_norm = math.sqrt(err2 / n)
            if err_norm < 1.0:
                if err_norm == 0.0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * err_norm**-0.2)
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


_step_rows_c = _jit(_step_rows)


def step_rows(*args: Any) -> None:
    """:func:`_step_rows` (its arguments but the last), with its scratch arrays (7, n)."""
    _step_rows_c(*args, np.empty((7, args[3].shape[1])))
