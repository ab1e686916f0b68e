"""The batch engine: many starts of one hybrid automaton advanced together, in lockstep.

Responsibility: ``HybridAutomaton, World, starts (N, n) → BatchRun`` (one trajectory, mode timeline
and run statistics per start), with the semantics of :func:`mitlnav.control.simulate.simulate`
(the reference, one ``solve_ivp`` per mode). Each start has its own time, step size, mode, phase
parameters, guards and events; the modes' rules are :mod:`mitlnav.control.modes`' (the same the
reference and the executor use) and the per-start state is a :class:`~mitlnav.control.fleet.Fleet`.
This module owns only the integration: scipy's ``RK45`` over arrays (:mod:`mitlnav.control.rk45`:
the same tableau, initial step, error norm and step-size control, the same dense output), events
located on that dense output as ``solve_ivp`` does, the stall watchdog on right-hand-side
evaluations (4 000 evaluations advancing simulated time by less than 1 ms) and the evaluation
budget — counted per start, so an outcome never depends on the machine or on the other starts.
There is no wall-clock watchdog. The field is evaluated over all the starts that share a mode at
once, with numpy or the compiled kernel (:mod:`mitlnav.control.kernels`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mitlnav.control import kernels
from mitlnav.control.disturbance import DisturbanceRows, disturbance_rows
from mitlnav.control.fleet import CHECK_PERIOD, Fleet, LegRun, Status
from mitlnav.control.flows import ModeRun, Outcome, initial_heading
from mitlnav.control.kernels import StepCode, Watch, field_rows, step_rows
from mitlnav.control.modes import TIME_LIMIT, Rule, distinct, enter_all, rules, stalled
from mitlnav.control.rk45 import (
    EXPONENT,
    MAX_FACTOR,
    MIN_FACTOR,
    SAFETY,
    A,
    B,
    C,
    E,
    P,
    comb,
    dense,
    dot,
    initial_step,
    locate,
    rms,
)
from mitlnav.control.robots import kinematics
from mitlnav.errors import SimulationError
from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import World

__all__ = ["BatchRun", "simulate_batch"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: The reference's stall watchdog: this many evaluations must advance simulated time by _STALL_DT.
_STALL_EVALS, _STALL_DT = 4_000, 1e-3

#: What an accepted step led to, per row: go on, its time bound, or a guard (its number, ≥ 0).
_GO_ON = -2


@dataclass(frozen=True)
class BatchRun:
    """One start's run, as the reference's ``Run`` reports it (without wall time).

    ``cause`` is a short key for grouping failures: ``""`` (done), ``"deadline"``, ``"collision"``,
    ``"workspace"``, ``"funnel"``, ``"stalled"``, ``"budget"`` or ``"integrator"``. ``obstacle_minima``
    maps every obstacle O to the least ‖x − c_O‖ − r_O over the samples (the minimum of the atom
    ¬O's robustness at the samples, for :class:`mitlnav.check.assess.Assessor`); ``min_clearance`` is
    the least of them minus the body radius.
    """

    start: tuple[float, ...]
    trajectory: Trajectory
    modes: tuple[ModeRun, ...]
    events: dict[str, float]
    outcome: Outcome
    reason: str
    cause: str
    min_clearance: float
    nearest_obstacle: str | None
    peak_speed: float
    rhs_evaluations: int
    steps: int
    obstacle_minima: Mapping[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    legs: tuple[LegRun, ...] = ()


class _Engine:
    """The lockstep RK45 of the batch engine over a fleet (see the module docstring)."""

    def __init__(
        self,
        h: HybridAutomaton,
        world: World,
        starts: Array,
        t_final: float,
        compiled: bool,
        disturbance: DisturbanceRows | None = None,
    ) -> None:
        period = CHECK_PERIOD if disturbance is not None else math.inf  # pushed off its way, it re-routes
        self.fleet = fl = Fleet(h, world, starts, t_final, check_period=period)
        self.rules = rules(fl)
        opts = world.simulation
        self.rtol, self.atol, self.max_step = opts.rtol, opts.atol, opts.max_step
        self.max_evals = opts.max_rhs_evaluations
        self.disturbance = disturbance
        # the whole RK45 step is compiled for the paper's model (ẋ = u); a speed limit, a unicycle or a
        # disturbance take the lockstep numpy step around the compiled field and robots.py's law
        self.plain = not fl.unicycle and fl.limit is None and disturbance is None
        self.compiled = compiled
        N, size = starts.shape
        self.N, self.n = N, size
        self.n_ev = max([len(k.guards) for k in self.rules.values()] + [1])
        self.f = np.zeros((N, size))
        self.h_abs = np.zeros(N)
        self.rejected = np.zeros(N, dtype=bool)
        self.g = np.zeros((N, self.n_ev))
        # the watchdog, per start (fleet.evals counts the evaluations)
        self.t_max = np.full(N, -np.inf)
        self.ck_t = np.full(N, -np.inf)
        self.t_low = np.full(N, np.inf)  # the earliest time evaluated since the checkpoint
        self.ck_evals = np.zeros(N, dtype=np.int64)
        self.stall_t = np.full(N, np.nan)
        self.stall_x = np.zeros((N, size))
        self.stall_ok = np.full(N, np.nan)
        self.stall_why: list[str] = [""] * N
        self.steps = np.zeros(N, dtype=np.int64)
        self._one: tuple[int, Any] | None = None  # a single start's field, and the epoch it was built at

    # -- right-hand side, with the per-start watchdog ---------------------------------------------
    def rhs(self, idx: IntArray, t: Array, x: Array, alive: BoolArray) -> Array:
        """ṡ at (t, s) for starts ``idx``: the field at the controlled points, driven through the
        robot's law (robots.py: saturation, the unicycle's v and ω) plus the run's disturbance w(t);
        ticks the watchdog of the alive ones."""
        fl = self.fleet
        if self.plain:
            out = self.field(idx, t, x)
        else:
            out = fl.robot.drive_rows(x, self.field(idx, t, fl.point(x)))
            if self.disturbance is not None:
                out[:, : fl.dim] += self.disturbance(idx, t)
        a = np.flatnonzero(alive)
        if a.size:
            self._tick(idx[a], t[a], x, a, alive)
        if not np.all(np.isfinite(out)):
            bad = ~np.all(np.isfinite(out), axis=1) & alive
            for j in np.flatnonzero(bad).tolist():
                i = int(idx[j])
                fl.fail(
                    i,
                    "failed",
                    f"non-finite field in mode {fl.names[fl.q[i]]} at t = {t[j]:.6g}",
                    "integrator",
                )
                alive[j] = False
                self.stall_t[i] = -1.0  # marks a failure handled with the stalls
            out[~np.isfinite(out)] = 0.0
        return out

    def _tick(self, ia: IntArray, ta: Array, x: Array, a: IntArray, alive: BoolArray) -> None:
        """One evaluation of the alive rows ``a`` (starts ``ia``): the stall check and the budget."""
        fl = self.fleet
        fl.evals[ia] += 1
        self.t_max[ia] = np.maximum(self.t_max[ia], ta)
        self.t_low[ia] = np.minimum(self.t_low[ia], ta)
        check = fl.evals[ia] - self.ck_evals[ia] >= _STALL_EVALS
        if check.any():
            ic = ia[check]
            stuck = self.t_low[ic] - self.ck_t[ic] < _STALL_DT
            for j, i in zip(np.flatnonzero(check)[stuck].tolist(), ic[stuck].tolist(), strict=True):
                self._stall(i, x[a[j]], "simulated time stopped advancing (step size collapsed)")
                alive[a[j]] = False
            ok = ic[~stuck]
            self.ck_t[ok], self.ck_evals[ok] = self.t_low[ok], fl.evals[ok]
            self.t_low[ic] = np.inf
        over = fl.evals[ia] > self.max_evals
        for j in np.flatnonzero(over & alive[a]).tolist():
            self._stall(
                int(ia[j]), x[a[j]], f"budget of {self.max_evals} right-hand-side evaluations exhausted"
            )
            alive[a[j]] = False

    def field(self, idx: IntArray, t: Array, x: Array) -> Array:
        """Σ of the modes' terms at (t, x) for the starts ``idx``: the compiled kernel, or numpy — or, for a
        batch of one, the start's one-state field with the fast paths of :mod:`~mitlnav.control.fields`
        (the same arithmetic to rounding: numpy's per-call cost would dominate a single start)."""
        fl = self.fleet
        if self.N == 1 and not self.compiled and x.shape[0] == 1:
            if self._one is None or self._one[0] != int(fl.epoch[0]):
                self._one = (int(fl.epoch[0]), fl.field_of(0))
            return self._one[1](float(t[0]), x[0])[None, :]
        if self.compiled:
            out = np.empty_like(x)
            field_rows(idx, fl.q[idx], t, x, out, fl.tables())
            return out
        return fl.field_numpy(idx, t, x)

    def field_numpy(self, idx: IntArray, t: Array, x: Array) -> Array:
        return self.fleet.field_numpy(idx, t, x)

    def _stall(self, i: int, x: Array, why: str) -> None:
        self.stall_t[i] = self.t_max[i]
        self.stall_x[i] = x
        self.stall_ok[i] = self.ck_t[i]
        self.stall_why[i] = why

    # -- mode entry --------------------------------------------------------------------------------
    def enter_all(self) -> None:
        for rule, run in enter_all(self.fleet, self.rules):
            self._start(run, rule)

    def _start(self, idx: IntArray, rule: Rule) -> None:
        """Begin a solve on [t, t_bound] for ``idx``: f0, the initial step (scipy's rule), the guards at t0."""
        fl = self.fleet
        lab = fl.label[idx]
        fl.sample(idx, fl.t[idx].copy(), fl.y[idx].copy(), lab.copy())
        t, y = fl.t[idx], fl.y[idx]
        span = fl.t_bound[idx] - t
        integ = span > 0.0
        done_now = idx[~integ]
        if done_now.size:
            rule.leave(done_now, TIME_LIMIT)
        idx, t, y, span = idx[integ], t[integ], y[integ], span[integ]
        if idx.size == 0:
            return
        alive = np.ones(idx.size, dtype=bool)
        f0 = self.rhs(idx, t, y, alive)
        self.h_abs[idx] = initial_step(
            y, f0, span, self.rtol, self.atol, self.max_step, lambda h0, y1: self.rhs(idx, t + h0, y1, alive)
        )
        self.f[idx] = f0
        self.rejected[idx] = False
        g = self.guards_at(rule, idx, t, y)
        self.g[idx, : g.shape[1]] = g
        self._end_stalls(idx[~alive])

    def guards_at(self, rule: Rule, idx: IntArray, t: Array, y: Array) -> Array:
        fl = self.fleet
        return np.stack([e.g(idx, t, fl.view(e.on, y)) for e in rule.guards], axis=1)

    # -- stalls ----------------------------------------------------------------------------------------
    def _end_stalls(self, idx: IntArray) -> None:
        fl = self.fleet
        for i in idx.tolist():
            name = fl.labels[fl.label[i]]
            if fl.cause[i] == "integrator":
                fl.stay(i, name, None, fl.reason[i])
                fl.goto(np.array([i]), "violated")
                continue
            # The reference replays the mode up to the last normal progress t_ok and ends at the stall
            # point: the samples in between are dropped when the trajectories are assembled.
            t_ok = min(float(self.stall_ok[i]), float(self.stall_t[i]))
            st, sx = float(self.stall_t[i]), self.stall_x[i]
            fl.cut[i] = (max(t_ok, float(fl.mode_t0[i])), st)
            if np.all(np.isfinite(sx)):
                fl.sample(np.array([i]), np.array([st]), sx[None, :].copy(), np.array([fl.label[i]]))
                fl.t[i], fl.y[i] = st, sx
            stalled(fl, i, self.stall_why[i])

    # -- one lockstep attempt ---------------------------------------------------------------------------
    def attempt_compiled(self) -> None:
        """One accepted RK45 step of every running start, in the compiled kernel (retries included)."""
        fl = self.fleet
        idx = np.flatnonzero(fl.status == Status.RUN)
        k = idx.size
        t, y, f = fl.t[idx], fl.y[idx], self.f[idx]
        h_abs = self.h_abs[idx]
        code = np.empty(k, dtype=np.int64)
        t_new, y_new, f_new = np.empty(k), np.empty((k, self.n)), np.empty((k, self.n))
        K = np.empty((k, 7, self.n))
        bad_x = np.zeros((k, self.n))
        step_rows(
            idx,
            fl.q[idx],
            t,
            y,
            f,
            h_abs,
            fl.t_bound[idx],
            float(self.max_step),
            float(self.rtol),
            float(self.atol),
            Watch(fl.evals, self.t_max, self.ck_t, self.ck_evals, int(self.max_evals), self.t_low),
            fl.tables(),
            code,
            t_new,
            y_new,
            f_new,
            K,
            bad_x,
        )
        self.h_abs[idx] = h_abs
        why = {
            StepCode.STALLED: "simulated time stopped advancing (step size collapsed)",
            StepCode.BUDGET: f"budget of {self.max_evals} right-hand-side evaluations exhausted",
        }
        for r in np.flatnonzero(code != StepCode.ACCEPTED).tolist():
            i = int(idx[r])
            name = fl.labels[fl.label[i]]
            c = StepCode(int(code[r]))
            if c in why:
                self._stall(i, bad_x[r], why[c])
            else:
                detail = (
                    "Required step size is less than spacing between numbers."
                    if c == StepCode.TOO_SMALL
                    else "non-finite field value"
                )
                fl.fail(
                    i,
                    "failed",
                    f"the integrator failed in mode {name} at t = {fl.t[i]:.6g}: {detail}",
                    "integrator",
                )
                if c == StepCode.TOO_SMALL:
                    fl.stay(i, name, None, fl.reason[i])
                    fl.goto(np.array([i]), "violated")
                    continue
                self.stall_t[i] = -1.0
        ended = idx[(code == StepCode.STALLED) | (code == StepCode.BUDGET) | (code == StepCode.NONFINITE)]
        self._end_stalls(ended)
        acc = code == StepCode.ACCEPTED
        if not acc.any():
            return
        Ka = np.ascontiguousarray(K[acc].transpose(1, 0, 2))
        Q = np.stack([comb(P[:, j], Ka) for j in range(4)], axis=-1)
        self._accepted(idx[acc], t[acc], y[acc], t_new[acc], y_new[acc], f_new[acc], Q, t_new[acc] - t[acc])

    def attempt(self) -> None:
        """One RK45 attempt of every running start, in numpy (a rejected attempt is retried next time)."""
        fl = self.fleet
        idx = np.flatnonzero(fl.status == Status.RUN)
        t, y, f = fl.t[idx], fl.y[idx], self.f[idx]
        fresh = ~self.rejected[idx]
        min_step = 10.0 * np.abs(np.nextafter(t, np.inf) - t)
        h_abs = self.h_abs[idx]
        h_abs = np.where(
            fresh, np.where(h_abs > self.max_step, self.max_step, np.maximum(h_abs, min_step)), h_abs
        )
        too_small = h_abs < min_step
        if too_small.any():
            for i in idx[too_small].tolist():
                name = fl.labels[fl.label[i]]
                fl.fail(
                    i,
                    "failed",
                    f"the integrator failed in mode {name} at t = {fl.t[i]:.6g}: Required step size is less than spacing between numbers.",
                    "integrator",
                )
                fl.stay(i, name, None, fl.reason[i])
            fl.goto(idx[too_small], "violated")
            keep = ~too_small
            idx, t, y, f, h_abs = idx[keep], t[keep], y[keep], f[keep], h_abs[keep]
        t_new = t + h_abs
        tb = fl.t_bound[idx]
        t_new = np.where(t_new > tb, tb, t_new)
        h = t_new - t
        h_abs = np.abs(h)
        alive = np.ones(idx.size, dtype=bool)
        K = np.empty((7, idx.size, self.n))
        K[0] = f
        for s in range(1, 6):
            dy = comb(A[s], K) * h[:, None]
            K[s] = self.rhs(idx, t + C[s] * h, y + dy, alive)
        y_new = y + h[:, None] * comb(B, K)
        f_new = self.rhs(idx, t + h, y_new, alive)
        K[6] = f_new
        scale = self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol
        err = comb(E, K) * h[:, None] / scale
        err_norm = rms(err)
        accept = err_norm < 1.0
        with np.errstate(divide="ignore"):
            grow = SAFETY * err_norm**EXPONENT
        factor = np.where(err_norm == 0.0, MAX_FACTOR, np.minimum(MAX_FACTOR, grow))
        factor = np.where(self.rejected[idx], np.minimum(1.0, factor), factor)
        self.h_abs[idx] = np.where(accept, h_abs * factor, h_abs * np.maximum(MIN_FACTOR, grow))
        self.rejected[idx] = ~accept
        # stalled starts end here, their attempt discarded
        self._end_stalls(idx[~alive])
        acc = accept & alive
        a_idx = idx[acc]
        if a_idx.size == 0:
            return
        Ka = K[:, acc, :]
        Q = np.stack([comb(P[:, j], Ka) for j in range(4)], axis=-1)  # (k, n, 4): K^T P
        self._accepted(a_idx, t[acc], y[acc], t_new[acc], y_new[acc], f_new[acc], Q, h[acc])

    def _accepted(
        self,
        a_idx: IntArray,
        t_old: Array,
        y_old: Array,
        t1: Array,
        y1: Array,
        f1: Array,
        Q: Array,
        hh: Array,
    ) -> None:
        """Accepted steps: guards located on the dense output, samples recorded, exits taken."""
        fl = self.fleet
        fl.t[a_idx], fl.y[a_idx], self.f[a_idx] = t1, y1, f1
        self.steps[a_idx] += 1
        t_end = t1.copy()
        what = np.full(a_idx.size, _GO_ON)
        qs = fl.q[a_idx]
        for qi in distinct(qs):
            sel = np.flatnonzero(qs == qi)
            rule = self.rules[qi]
            ii = a_idx[sel]
            g_old = self.g[ii, : len(rule.guards)]
            g_new = self.guards_at(rule, ii, t1[sel], y1[sel])
            self.g[ii, : len(rule.guards)] = g_new
            dirs = rule.directions
            up = (g_old <= 0) & (g_new >= 0)
            down = (g_old >= 0) & (g_new <= 0)
            active = (up & (dirs > 0)) | (down & (dirs < 0))
            roots = np.full(active.shape, np.inf)
            for e_i, ev in enumerate(rule.guards):
                rows = np.flatnonzero(active[:, e_i])
                if rows.size:
                    r = sel[rows]
                    on = ev.on

                    def g_on(i: IntArray, tt: Array, yy: Array, g: object = ev.g, on: str = on) -> Array:
                        return g(i, tt, fl.view(on, yy))  # type: ignore[operator, no-any-return]

                    roots[rows, e_i] = locate(
                        g_on,
                        ii[rows],
                        t_old[r],
                        t1[r],
                        y_old[r],
                        Q[r],
                        hh[r],
                        g_old[rows, e_i],
                        g_new[rows, e_i],
                    )
            any_ev = active.any(axis=1)
            first = np.argmin(roots, axis=1)
            what[sel[any_ev]] = first[any_ev]
            t_end[sel[any_ev]] = roots[any_ev, first[any_ev]]
            finished = ~any_ev & (t1[sel] == fl.t_bound[ii])
            what[sel[finished]] = TIME_LIMIT
        # samples of the steps (chords subdivided, as the reference resamples its dense output)
        ev_rows = what >= 0
        y_end = y1.copy()
        if ev_rows.any():
            y_end[ev_rows] = dense(t_old[ev_rows], hh[ev_rows], y_old[ev_rows], Q[ev_rows], t_end[ev_rows])
        chord = np.sqrt(dot(y_end - y_old, y_end - y_old))
        dt = t_end - t_old
        n_sub = np.maximum(np.maximum(np.ceil(2.0 * chord / fl.ds), np.ceil(dt / fl.dt_max)), 1).astype(
            np.int64
        )
        rep = np.repeat(np.arange(a_idx.size), n_sub)
        k = np.arange(rep.size) - np.repeat(np.cumsum(n_sub) - n_sub, n_sub) + 1
        ts = t_old[rep] + dt[rep] * k / n_sub[rep]
        last = np.cumsum(n_sub) - 1
        ts[last] = t_end
        xs = dense(t_old[rep], hh[rep], y_old[rep], Q[rep], ts)
        xs[last] = y_end
        if not np.all(np.isfinite(xs)):
            raise SimulationError("non-finite state in the batch engine: the integrator diverged")
        fl.sample(a_idx[rep], ts, xs, fl.label[a_idx][rep])
        # exits
        fl.t[a_idx[ev_rows]] = t_end[ev_rows]
        fl.y[a_idx[ev_rows]] = y_end[ev_rows]
        for qi in distinct(qs):
            rule = self.rules[qi]
            for w in distinct(what[(qs == qi) & (what > _GO_ON)]):
                rule.leave(a_idx[(qs == qi) & (what == w)], int(w))

    def run(self) -> list[BatchRun]:
        self.enter_all()
        fl = self.fleet
        while np.any(fl.status == Status.RUN):
            if self.compiled and self.plain:
                self.attempt_compiled()
            else:
                self.attempt()
            self.enter_all()
        return self.results()

    def results(self) -> list[BatchRun]:
        fl = self.fleet
        out = []
        for i, r in enumerate(fl.records()):
            tr = r.trajectory
            out.append(
                BatchRun(
                    tuple(float(v) for v in tr.x[0]) if len(tr.t) else (),
                    tr,
                    r.modes,
                    r.events,
                    r.outcome,
                    r.reason,
                    r.cause,
                    r.min_clearance,
                    r.nearest_obstacle,
                    r.peak_speed,
                    int(fl.evals[i]),
                    int(self.steps[i]),
                    r.obstacle_minima,
                    r.notes,
                    r.legs,
                )
            )
        return out


def simulate_batch(
    h: HybridAutomaton,
    world: World,
    starts: Sequence[Sequence[float]] | Array,
    *,
    t_final: float,
    engine: str = "auto",
    disturbance_seeds: Sequence[int] | None = None,
) -> list[BatchRun]:
    """Run the automaton from every start (rows of ``starts``) until ``t_final``, together.

    The result for each start is what :func:`mitlnav.control.simulate.simulate` reports for it
    (same outcome, event times and clearances to the integrator's tolerance), without wall time —
    for every robot of :mod:`mitlnav.control.robots` (the single integrator with or without a
    speed limit, the unicycle) and under the world's ``simulation.disturbance``.

    ``starts`` has shape (N, n), the body centres; a unicycle's rows may also be full states
    (x, y, θ), else it starts facing the first goal (:func:`~mitlnav.control.flows.initial_heading`).
    ``disturbance_seeds`` (N integers) gives each run its own seed of the world's disturbance (row i
    flies exactly the w(t) that :func:`simulate` flies with ``simulation.disturbance.seed =
    disturbance_seeds[i]``); by default every row uses the world's seed. ``engine`` is ``auto``
    (the compiled kernel when numba is installed), ``numba`` or ``numpy``. A world whose robot has a
    ``control_rate`` is flown in its sampled loop instead, start by start, by the executor
    (:func:`mitlnav.control.sampled.simulate_sampled`; the row's seed also seeds its pose errors).

    Raises
    ------
    SimulationError
        For a mode kind the engine does not know, bad starts or seeds, or a non-finite state.
    """
    x0 = np.asarray(starts, dtype=float)
    robot = kinematics(world.robot, world.dimension)
    sizes = sorted({world.dimension, robot.state_size})
    if x0.ndim != 2 or x0.shape[1] not in sizes:
        want = " or ".join(f"(N, {m})" for m in sizes)
        raise SimulationError(f"starts must have shape {want}, got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise SimulationError("starts must be finite")
    if x0.shape[0] == 0:
        return []
    if engine not in ("auto", "numba", "numpy"):
        raise ValueError(f"engine must be auto, numba or numpy, got {engine!r}")
    if engine == "numba" and not kernels.available():
        raise SimulationError("the numba field kernel is not available (numba is not installed)")
    if x0.shape[1] != robot.state_size:
        x0 = np.array([robot.initial(x, initial_heading(h, world, x)) for x in x0], dtype=float)
    d = world.simulation.disturbance
    if disturbance_seeds is None:
        seeds: list[int] = [d.seed if d is not None else 0] * len(x0)
    else:
        seeds = [int(v) for v in disturbance_seeds]
        if len(seeds) != len(x0) or any(v < 0 for v in seeds):
            raise SimulationError(f"disturbance_seeds must be {len(x0)} non-negative integers")
    if world.robot.sampled:
        return _sampled(h, world, x0, t_final, seeds)
    compiled = engine != "numpy" and kernels.available()
    return _Engine(h, world, x0, t_final, compiled, disturbance_rows(d, world.dimension, seeds)).run()


def _sampled(
    h: HybridAutomaton, world: World, x0: Array, t_final: float, seeds: Sequence[int]
) -> list[BatchRun]:
    """A sampled-data world's starts, each flown by the executor in its control loop exactly as
    :func:`mitlnav.control.sampled.simulate_sampled` flies it (row i with ``seeds[i]`` for both its
    disturbance and its pose errors), one after the other."""
    from dataclasses import replace

    from mitlnav.control.sampled import simulate_sampled

    d = world.simulation.disturbance
    out = []
    for row, seed in zip(x0, seeds, strict=True):
        w = (
            world
            if d is None
            else replace(world, simulation=replace(world.simulation, disturbance=replace(d, seed=seed)))
        )
        r = simulate_sampled(h, w, x0=row, t_final=t_final, noise_seed=seed)
        minima = {
            o: float(
                np.min(np.linalg.norm(r.trajectory.x - np.asarray(w.ball(o).center), axis=1))
                - w.ball(o).radius
            )
            for o in w.obstacles
        }
        out.append(
            BatchRun(
                tuple(float(v) for v in r.trajectory.x[0]),
                r.trajectory,
                r.modes,
                r.events,
                r.outcome,
                r.reason,
                _cause(r.outcome, r.reason),
                r.min_clearance,
                r.nearest_obstacle,
                r.peak_speed,
                r.rhs_evaluations,
                r.rhs_evaluations,
                minima,
                r.notes,
                r.legs,
            )
        )
    return out


def _cause(outcome: str, reason: str) -> str:
    """The short key of a sampled run's failure (as the lockstep engine's ``cause``)."""
    if outcome == "done":
        return ""
    for key, words in (("deadline", "deadline"), ("collision", "avoided set"), ("workspace", "workspace")):
        if words in reason:
            return key
    return "violated"
