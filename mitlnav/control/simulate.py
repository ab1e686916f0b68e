"""Simulation of a hybrid automaton in a world: one ``solve_ivp`` per mode, guards as terminal events.

Responsibility: ``HybridAutomaton, World → Run`` (a :class:`~mitlnav.trajectory.Trajectory` plus the
mode timeline and run statistics). At each switch the mode's controller is built from the state
and the time left (eqs. 7–9, as the paper's phase-B parameters arise); the flow is u_γ + Σu_β in
reach modes and u_ψ + Σu_β in task modes (eq. 31, CDC Fig. 3). Guards are checked on mode entry
too (a guard already true fires at once, with zero dwell); a reach mode that runs out of time
switches to ``violated`` (deadline expiry); a collision, leaving the workspace or leaving the
funnel (ξ ≥ 1) does too. Watchdogs on right-hand-side evaluations, on progress of simulated
time and on wall time turn a stall (the Zeno-like trap of docs/paper.md §2, docs/numerics.md §3) into a ``violated``
outcome that names the time, the mode and the nearest sets, never a hang. No NaN reaches the
trajectory: every state is checked.

Only this module imports ``scipy.integrate``.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from mitlnav.control.disturbance import disturbance_signal
from mitlnav.control.fields import Field
from mitlnav.control.fleet import CHECK_PERIOD, Fleet, Status
from mitlnav.control.flows import ModeRun, initial_heading
from mitlnav.control.modes import TIME_LIMIT, Guardfn, Rule, enter_all, failed, rules, stalled
from mitlnav.control.robots import SPEED_HEADROOM, kinematics
from mitlnav.control.run import Run
from mitlnav.errors import SimulationError
from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.world.model import World

__all__ = ["ModeRun", "Run", "simulate", "initial_heading"]

Array = NDArray[np.float64]


class _Stall(Exception):
    def __init__(self, t: float, x: Array, why: str, t_ok: float) -> None:
        self.t, self.x, self.why, self.t_ok = t, x, why, t_ok


class _Watch:
    """Counts right-hand-side evaluations and watches progress and wall time (docs/numerics.md §3)."""

    def __init__(self, max_evals: int, max_wall: float, started: float) -> None:
        self.evals = 0
        self.max_evals = max_evals
        self.max_wall = max_wall
        self.started = started
        self.t_max = -math.inf
        self.checkpoint_t = -math.inf
        self.checkpoint_evals = 0
        # the earliest time evaluated since the checkpoint: progress is measured on it, not on the
        # latest, which solve_ivp's first-step probe can set at the end of a mode's span at once
        self.t_low = math.inf
        self.last_x: Array | None = None

    def tick(self, t: float, x: Array) -> None:
        self.evals += 1
        self.t_max = max(self.t_max, t)
        self.t_low = min(self.t_low, t)
        self.last_x = x
        if self.evals % 256 == 0 and _time.perf_counter() - self.started > self.max_wall:
            raise _Stall(
                self.t_max, x, f"wall-time budget of {self.max_wall:g} s exhausted", self.checkpoint_t
            )
        if self.evals - self.checkpoint_evals >= 4_000:
            # Zeno-like stall: 4 000 evaluations (about 650 RK45 steps) that advanced simulated time
            # by less than 1 ms; a healthy run needs one to a few dozen steps per millisecond.
            if self.t_low - self.checkpoint_t < 1e-3:
                raise _Stall(
                    self.t_max, x, "simulated time stopped advancing (step size collapsed)", self.checkpoint_t
                )
            self.checkpoint_t, self.checkpoint_evals, self.t_low = self.t_low, self.evals, math.inf
        if self.evals > self.max_evals:
            raise _Stall(
                self.t_max,
                x,
                f"budget of {self.max_evals} right-hand-side evaluations exhausted",
                self.checkpoint_t,
            )


def _resample(sol: Any, t_steps: Array, ds: float, dt_max: float) -> tuple[Array, Array]:
    """Samples from the dense output with consecutive samples at most ``ds`` apart in space
    and ``dt_max`` apart in time (chords of each solver step are subdivided)."""
    xs_steps: Array = np.asarray(sol.sol(t_steps).T, dtype=float)
    if len(t_steps) < 2:
        return t_steps, xs_steps
    chord = np.linalg.norm(np.diff(xs_steps, axis=0), axis=1)
    dt = np.diff(t_steps)
    # the chord underestimates the arc within a step; a factor 2 and the time cap cover curvature
    n_sub = np.maximum(np.ceil(2.0 * chord / ds), np.ceil(dt / dt_max)).astype(int)
    n_sub = np.maximum(n_sub, 1)
    pieces = [t_steps[:1]]
    for i in range(len(dt)):
        pieces.append(t_steps[i] + dt[i] * np.arange(1, n_sub[i] + 1) / n_sub[i])
    t = np.concatenate(pieces)
    t[-1] = t_steps[-1]
    return t, sol.sol(t).T


# ---------------------------------------------------------------------------------------------------
# One stay in a mode: integrate until a terminal guard, the time bound or a stall


@dataclass(frozen=True, slots=True)
class _Segment:
    """What one integration of a mode produced: samples, the guard that ended it (or None), a stall."""

    t: Array
    x: Array
    fired: int | None = None
    stall: str | None = None


@dataclass(frozen=True, slots=True, eq=False)
class _Guard:
    """A mode's terminal guard (:class:`~mitlnav.control.modes.Guardfn`) as the scalar event ``solve_ivp``
    reads: g(t, s) with ``terminal`` and ``direction``, evaluated at the robot's controlled point or body
    centre of the full state s."""

    guard: Guardfn
    fleet: Fleet
    terminal: bool = True

    @property
    def direction(self) -> float:
        return self.guard.direction

    def __call__(self, t: float, s: Array) -> float:
        return float(self.guard.g(_ZERO, np.array([t]), self.fleet.view(self.guard.on, s[None, :]))[0])


_ZERO = np.zeros(1, dtype=np.int64)


class _ReplayOverrun(Exception):
    """The replay of a stalled segment needed more work than the first pass did to get there."""


def _replay(solve: Any, f: Any, t: float, t_ok: float, evals_first: int) -> Any:
    """Re-integrate a stalled segment from ``t`` to ``t_ok``, the last time progress was normal.

    RK45 is deterministic, so the replay takes the first pass's steps, and ``t_ok`` — one
    ``max_step`` before the checkpoint — is a time an accepted step of that pass reached: it gets
    there with at most the ``evals_first`` evaluations the pass made in this segment. Should it
    not (docs/numerics.md §3: a crawl into the region where the step size collapsed would take
    millions of evaluations), past ``evals_first`` plus one progress window the path into the
    stall is dropped (``None``) and the segment keeps only its two ends.
    """
    limit = max(evals_first, 0) + 4_000
    count = 0

    def counted(tt: float, xx: Array) -> Array:
        nonlocal count
        count += 1
        if count > limit:
            raise _ReplayOverrun
        return f(tt, xx)  # type: ignore[no-any-return]

    try:
        return solve(t_ok, counted)
    except _ReplayOverrun:
        return None


class _Reference:
    """One start flown through the modes' rules with one ``solve_ivp`` (RK45, dense output) per stay."""

    def __init__(
        self, h: HybridAutomaton, world: World, state: Array, t_final: float, started: float
    ) -> None:
        opts = world.simulation
        self.disturbance = disturbance_signal(opts.disturbance, world.dimension)
        period = (
            CHECK_PERIOD if self.disturbance is not None else math.inf
        )  # pushed off its way, it re-routes
        self.fleet = Fleet(h, world, state[None, :], t_final, check_period=period)
        self.rules = rules(self.fleet)
        self.watch = _Watch(opts.max_rhs_evaluations, opts.max_wall_time, started)
        self.notes: list[str] = []

    def run(self) -> None:
        fl = self.fleet
        pending = enter_all(fl, self.rules)
        while pending:
            rule, _ = pending[0]
            self._stay(rule)
            pending = enter_all(fl, self.rules)

    def _stay(self, rule: Rule) -> None:
        """Integrate the one start in ``rule``'s mode from its state to the time bound or a guard."""
        fl, i = self.fleet, 0
        t, x = float(fl.t[i]), fl.y[i].copy()
        lab = np.array([fl.label[i]])
        t_limit = float(fl.t_bound[i])
        if not t_limit > t:
            fl.sample(_ZERO, np.array([t]), x[None, :], lab)
            rule.leave(_ZERO, TIME_LIMIT)
            return
        field = fl.field_of(i)
        seg = self._integrate(t, x, t_limit, field, [_Guard(g, fl) for g in rule.guards])
        fl.evals[i] = self.watch.evals
        if seg is None:
            return
        fl.sample(np.zeros(len(seg.t), dtype=np.int64), seg.t, seg.x, np.repeat(lab, len(seg.t)))
        fl.t[i], fl.y[i] = float(seg.t[-1]), np.asarray(seg.x[-1], dtype=float)
        self.notes.extend(self._saturation(fl.labels[fl.label[i]], seg, field))
        if seg.stall is not None:
            stalled(fl, i, seg.stall)
        else:
            rule.leave(_ZERO, TIME_LIMIT if seg.fired is None else seg.fired)

    def _integrate(
        self, t: float, x: Array, t_limit: float, field: Field, events: list[_Guard]
    ) -> _Segment | None:
        """Integrate the robot driven by ``field`` from (t, x) to ``t_limit`` or the first terminal guard
        (RK45 with dense output); ``None`` when the integrator failed (the run is then ``failed``)."""
        fl = self.fleet
        opts = fl.world.simulation
        watch = self.watch
        f = fl.robot.closed_loop(field, self.disturbance)

        def rhs(tt: float, xx: Array) -> Array:
            watch.tick(tt, xx)
            return f(tt, xx)

        def solve(t_end: float, fun: Any) -> Any:
            return solve_ivp(
                fun,
                (t, t_end),
                x,
                method="RK45",
                rtol=opts.rtol,
                atol=opts.atol,
                max_step=opts.max_step,
                dense_output=True,
                events=events,
            )

        evals_before = watch.evals
        try:
            sol = solve(t_limit, rhs)
        except _Stall as stall:
            # Replay, without the watchdog, up to the last time progress was normal, so that the
            # trace keeps the path that led into the stall; then end at the stall point.
            # the checkpoint is the latest time the right-hand side was evaluated, perhaps a trial
            # point of a step later rejected; an accepted step got within one step (≤ max_step) of it
            t_ok = min(stall.t_ok, stall.t) - opts.max_step
            replay = _replay(solve, f, t, t_ok, watch.evals - evals_before) if t_ok > t else None
            if replay is not None:
                tt, xx = _resample(replay, replay.t, fl.ds, fl.dt_max)
            else:
                tt, xx = np.array([t]), x[None, :]
            if stall.t > tt[-1] and stall.x is not None and np.all(np.isfinite(stall.x)):
                tt, xx = np.append(tt, stall.t), np.vstack([xx, stall.x])
            return _Segment(tt, xx, stall=stall.why)
        if sol.status < 0:
            fl.sample(_ZERO, np.array([t]), x[None, :], np.array([fl.label[0]]))
            failed(fl, 0, str(sol.message))
            return None
        tt, xx = _resample(sol, sol.t, fl.ds, fl.dt_max)
        if not np.all(np.isfinite(xx)):
            bad = int(np.argmax(~np.all(np.isfinite(xx), axis=1)))
            raise SimulationError(
                f"non-finite state in mode {fl.labels[fl.label[0]]} at t = {tt[bad]:.6g}: the integrator diverged"
            )
        fired = None
        if sol.status == 1:
            fired = next((k for k, te in enumerate(sol.t_events) if len(te)), None)
        return _Segment(tt, xx, fired)

    def _saturation(self, q: str, seg: _Segment, field: Field) -> tuple[str, ...]:
        """Where the speed limit saturated the field (then, but for u_γ's speed-limited funnel,
        docs/design.md §4, the funnel's rate and so the deadline is not guaranteed)."""
        fl = self.fleet
        limit = fl.world.robot.max_speed
        if limit is None or len(seg.t) < 2:
            return ()
        u = np.linalg.norm(fl.robot.commanded(field, seg.t, seg.x), axis=-1)
        over = u > SPEED_HEADROOM * limit * (1.0 + 1e-9)
        if not np.any(over):
            return ()
        dt = np.diff(seg.t)
        busy = float(np.sum(dt[over[:-1]]))
        qi = int(fl.q[0])
        speed_limited = bool(fl.has_att[qi]) and float(fl.k_v_t1[0, 1]) > 0.0
        return (
            f"mode {q}: the field asked for up to {float(u.max()):.4g} > {SPEED_HEADROOM:g}·max_speed on "
            f"{busy:.3g} s of [{seg.t[0]:.4g}, {seg.t[-1]:.4g}] and was saturated"
            + (
                " (u_γ's speed-limited funnel: the robot runs ahead of it at the limit)"
                if speed_limited
                else ": its deadline is not guaranteed"
            ),
        )


def simulate(h: HybridAutomaton, world: World, *, x0: ArrayLike | None = None, t_final: float) -> Run:
    """Run the automaton from ``x0`` (default ``world.start``) until ``t_final`` (the formula's horizon
    or the plan's end): the reference engine, one ``solve_ivp`` per stay in a mode, through the modes'
    rules of :mod:`mitlnav.control.modes` (the batch engine and the executor use the same).

    Parameters
    ----------
    h : HybridAutomaton
    world : World
        Geometry, tasks, controller and integrator options.
    x0 : array_like, shape (n,) or (3,), optional
        The start position (the body centre); ``world.start`` when omitted. A unicycle starts facing
        the first goal (:func:`initial_heading`) unless ``x0`` is a full state (x, y, θ).
    t_final : float
        End of the simulated trace; the final ``done`` (or ``violated``) mode holds position until then.

    Raises
    ------
    SimulationError
        When the integrator produces a non-finite state (never silently).
    """
    started = _time.perf_counter()
    robot = kinematics(world.robot, world.dimension)
    start = np.array(world.start if x0 is None else x0, dtype=float)
    if start.shape not in ((world.dimension,), (robot.state_size,)) or not np.all(np.isfinite(start)):
        raise SimulationError(
            f"start state {start.tolist()} is not a finite point of R^{world.dimension} "
            f"(or a state of size {robot.state_size})"
        )
    state = robot.initial(start, initial_heading(h, world, start))
    ref = _Reference(h, world, state, t_final, started)
    ref.run()
    fl = ref.fleet
    if fl.status[0] != Status.OVER:  # pragma: no cover - enter_all runs every start to its end
        raise SimulationError("the run did not reach a terminal mode")
    r = fl.records()[0]
    return Run(
        r.trajectory,
        r.modes,
        r.events,
        r.outcome,
        r.reason,
        r.min_clearance,
        r.nearest_obstacle,
        r.peak_speed,
        int(ref.watch.evals),
        _time.perf_counter() - started,
        tuple(r.notes) + tuple(ref.notes),
        world.margin,
        world.robot.max_speed,
        r.legs,
    )
