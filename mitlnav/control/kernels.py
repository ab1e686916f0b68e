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


def _field_rows(
    idx: Any,
    qs: Any,
    t: Any,
    x: Any,
    out: Any,
    has_att: Any,
    att_c: Any,
    rho0: Any,
    rho_inf: Any,
    lam: Any,
    t0: Any,
    k: float,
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
    rows, n = x.shape
    m = all_r.shape[0]
    e = np.empty(n)
    e_hat = np.empty(n)
    q = np.empty(n)
    grad = np.empty(n)
    side = np.empty(n)
    for r in range(rows):
        i = idx[r]
        qi = qs[r]
        for c in range(n):
            out[r, c] = 0.0
        # u_γ (eq. 15) with this start's phase
        if has_att[qi]:
            ee = 0.0
            for c in range(n):
                e[c] = x[r, c] - att_c[qi, c]
                ee += e[c] * e[c]
            decay = (rho0[i] - rho_inf[i]) * math.exp(-lam[i] * (t[r] - t0[i]))
            rho = decay + rho_inf[i]
            xi = min(ee / rho, _XI_MAX)
            g = k * -math.log1p(-xi) + 0.5 * lam[i] * decay / rho
            for c in range(n):
                out[r, c] -= g * e[c]
        code = task_code[qi]
        if code == 1:  # circle (Section V, task A)
            a = 0.0
            b = 0.0
            for c in range(n):
                e[c] = x[r, c] - task_c[qi, c]
                a += e[c] * u1[i, c]
                b += e[c] * u2[i, c]
            rho_c = math.hypot(a, b)
            for c in range(n):
                in_plane = a * u1[i, c] + b * u2[i, c]
                oop = -1.0 * (e[c] - in_plane)
                if rho_c > 0.0:
                    tangent = sign[qi] * (b * u1[i, c] - a * u2[i, c]) / rho_c
                    radial = -1.0 * ((rho_c - circ_r[i]) / rho_c) * in_plane
                    out[r, c] += speed[qi] * tangent + radial + oop
                else:
                    out[r, c] += oop
        elif code == 2:  # finite-time convergence (Section V, task B)
            ee = 0.0
            for c in range(n):
                e[c] = x[r, c] - task_c[qi, c]
                ee += e[c] * e[c]
            s = conv_gain[qi] / math.sqrt(max(math.sqrt(ee), 1e-4))
            for c in range(n):
                out[r, c] -= s * e[c]
        # u_β (eqs. 28–32) over the avoided sets whose δ-shell holds x
        for j in range(m):
            if not avoid[qi, j]:
                continue
            qq = 0.0
            for c in range(n):
                q[c] = x[r, c] - all_c[j, c]
                qq += q[c] * q[c]
            r2 = all_r[j] * all_r[j]
            d = qq - r2
            if not d < shell[qi, j]:
                continue
            ee = 0.0
            qe = 0.0
            for c in range(n):
                e[c] = x[r, c] - goal[qi, c]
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
                out[r, c] += gain * grad[c]


field_rows = njit(cache=True, nogil=True)(_field_rows) if _HAVE_NUMBA else _field_rows
