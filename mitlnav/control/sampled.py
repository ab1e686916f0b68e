"""Sampled-data simulation: the executor in a control loop around a simulated base.

Responsibility: ``HybridAutomaton, World (with robot.control_rate) → Run``. At every tick (every
1/``control_rate`` seconds) the pose is measured — the true position plus a seeded error of norm at
most ``localization_noise`` — and handed, with its time, to the :class:`~mitlnav.control.executor.
Executor`; its command takes effect ``latency`` later and is held until the next command does; the
base tracks it (:class:`~mitlnav.control.plant.Base`: its lag and acceleration limit) under the
world's disturbance. The trajectory is the true body centre, sampled along the way (exactly along
each held segment), with a sample at each of the automaton's switches; each sample carries the
automaton's mode, which the executor switches at the instant it locates between two ticks (a
region's entry, a clock's bound: docs/numerics.md §9), one tick or less before the commands of the
new mode take effect. numpy only.

This is the loop a robot runs (docs/robot.md); the continuous-time reference is
:mod:`mitlnav.control.simulate` (a world without ``control_rate``).
"""

from __future__ import annotations

import math
import time as _time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.control.disturbance import disturbance_signal
from mitlnav.control.executor import Command, Executor, at_switches, mode_at, start_state
from mitlnav.control.fleet import Fleet
from mitlnav.control.flows import ModeRun, Outcome
from mitlnav.control.plant import Base
from mitlnav.control.run import Loop, Run
from mitlnav.errors import SimulationError
from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import World

__all__ = ["simulate_sampled", "noise_offsets"]

Array = NDArray[np.float64]

#: Two times closer than this (s) are one: a tick's time plus the latency, and the next tick's.
_TIE = 1e-9


def noise_offsets(bound: float, n: int, count: int, seed: int) -> Array:
    """``count`` seeded position errors uniform in the ball of radius ``bound`` in ℝⁿ."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(count, n))
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    r = bound * rng.uniform(0.0, 1.0, size=(count, 1)) ** (1.0 / n)
    out: Array = d * r
    return out


def simulate_sampled(
    h: HybridAutomaton,
    world: World,
    *,
    x0: ArrayLike | None = None,
    t_final: float,
    noise_seed: int = 0,
) -> Run:
    """Fly the automaton in the world's sampled control loop from ``x0`` (default ``world.start``) until
    ``t_final`` (see the module docstring); ``noise_seed`` seeds the pose's errors.

    Raises
    ------
    SimulationError
        For a world without ``robot.control_rate``, a start that is not a finite point, or more ticks
        than ``simulation.max_rhs_evaluations`` allows (one tick counts as one evaluation).
    """
    r = world.robot
    started = _time.perf_counter()
    period = r.period
    ticks = _ticks(world, t_final)
    start = np.asarray(world.start if x0 is None else x0, dtype=float)
    state = start_state(h, world, start)
    if not np.all(np.isfinite(state)):
        raise SimulationError(f"start state {start.tolist()} is not finite")
    ex = Executor(h, world, start_time=0.0)
    base = Base.of(r)
    w = disturbance_signal(world.simulation.disturbance, world.dimension)
    n = world.dimension
    noise = noise_offsets(r.localization_noise, n, ticks, noise_seed) if r.localization_noise > 0 else None
    vel = np.zeros(2 if r.is_unicycle else n)
    # the commands in flight: (time it takes effect, command, mode label of the tick that issued it)
    pending: list[tuple[float, Array, str]] = []
    current = np.zeros_like(vel)
    label = ex.mode
    ts: list[float] = [0.0]
    xs: list[Array] = [state.copy()]
    labels: list[str] = [label]
    flags: list[bool] = [False]
    t = 0.0
    cmd = None
    for k in range(ticks):
        t_k = k * period
        # the plant from t to this tick, switching commands as they take effect
        state, vel, current, label, t = _fly(
            base, state, vel, current, label, pending, t, t_k, w, ts, xs, labels, flags
        )
        measured = state.copy()
        if noise is not None:
            measured[:n] += noise[k]
        cmd = ex.step(t_k, measured)
        pending.append((t_k + r.latency, np.asarray(cmd.u, dtype=float), cmd.mode))
    state, vel, current, label, t = _fly(
        base, state, vel, current, label, pending, t, max(t_final, t), w, ts, xs, labels, flags
    )
    f = ex.fleet
    assert f is not None and cmd is not None and r.control_rate is not None  # _ticks checked the rate
    outcome: Outcome = "done" if cmd.status == "done" else "violated"
    reason, timeline = _ending(cmd, f, t_final)
    traj = _trajectory(ts, xs, labels, flags, ex, world, timeline)
    min_cl, nearest, peak = _statistics(world, traj)
    loop = Loop(
        r.control_rate,
        r.latency,
        r.localization_noise,
        noise_seed,
        r.response_time,
        r.max_accel,
        ticks,
    )
    return Run(
        traj,
        tuple(timeline),
        ex.events,
        outcome,
        reason if reason else ("every task completed" if outcome == "done" else ""),
        min_cl,
        nearest,
        peak,
        ticks,
        _time.perf_counter() - started,
        tuple(f.notes[0]),
        world.margin,
        r.max_speed,
        tuple(f.legs_flown[0]),
        loop,
    )


def _ticks(world: World, t_final: float) -> int:
    """The ticks of a sampled run to ``t_final``; a SimulationError without a rate or beyond the budget."""
    r = world.robot
    if r.control_rate is None:
        raise SimulationError("a sampled-data run needs robot.control_rate (Hz) in the world")
    ticks = int(math.floor(t_final / r.period + 1e-9)) + 1
    budget = world.simulation.max_rhs_evaluations
    if ticks > budget:
        raise SimulationError(
            f"a sampled run of {t_final:.6g} s at {r.control_rate:g} Hz is {ticks} ticks, more than "
            f"simulation.max_rhs_evaluations = {budget} allows (one tick counts as one); raise it in the "
            "world file, or shorten the mission"
        )
    return ticks


def _ending(cmd: Command, f: Fleet, t_final: float) -> tuple[str, list[ModeRun]]:
    """The run's reason and its mode timeline to ``t_final``: a mode still running at the end of the
    trace is closed there, and a terminal mode holds to the end."""
    reason = cmd.reason
    timeline = list(f.timeline[0])
    if cmd.status == "running":
        reason = f"the trace ended at t = {t_final:.4g} s with mode {cmd.mode} still running"
        timeline.append(ModeRun(cmd.mode, float(f.mode_t0[0]), t_final, None, "end of the trace"))
    elif timeline and not timeline[-1].end == t_final:
        last = timeline[-1]  # the terminal mode holds to the end of the trace
        timeline[-1] = ModeRun(last.name, last.start, max(last.start, t_final), last.event, last.exit)
    return reason, timeline


def _fly(
    base: Base,
    state: Array,
    vel: Array,
    current: Array,
    label: str,
    pending: list[tuple[float, Array, str]],
    t: float,
    t_end: float,
    w: object,
    ts: list[float],
    xs: list[Array],
    labels: list[str],
    flags: list[bool],
) -> tuple[Array, Array, Array, str, float]:
    """The plant from ``t`` to ``t_end``: each pending command takes effect at its time."""
    while t < t_end - _TIE:
        nxt = t_end
        if pending and pending[0][0] <= t + _TIE:  # times a rounding apart are one time
            _, current, label = pending.pop(0)
            ts.append(t)  # the new command's mode holds from now: a sample at the switch carries it
            xs.append(state.copy())
            labels.append(label)
            flags.append(True)
            continue
        if pending and pending[0][0] < t_end:
            nxt = pending[0][0]
        samples: list[tuple[float, Array]] = []
        state, vel = base.advance(state, vel, current, t, nxt - t, w, samples)  # type: ignore[arg-type]
        for tt, ss in samples:
            ts.append(tt)
            xs.append(ss)
            labels.append(label)
            flags.append(False)
        t = nxt
    while pending and pending[0][0] <= t + _TIE:
        _, current, label = pending.pop(0)
        ts.append(t)
        xs.append(state.copy())
        labels.append(label)
        flags.append(True)
    return state, vel, current, label, t


def _trajectory(
    ts: list[float],
    xs: list[Array],
    labels: list[str],
    flags: list[bool],
    ex: Executor,
    world: World,
    timeline: list[ModeRun],
) -> Trajectory:
    ts, xs, flags = at_switches(ts, xs, flags, timeline, world.robot.is_unicycle)
    labels = [mode_at(timeline, tt) for tt in ts]
    t = np.asarray(ts, dtype=float)
    s = np.asarray(xs, dtype=float)
    keep = np.concatenate([np.diff(t) > _TIE, [True]])  # of samples at one time the last one (its mode) wins
    if not np.all(np.isfinite(s)):
        raise SimulationError("non-finite state in the sampled run")
    # a tick whose sample gave way to a later one at the same time still marks that time
    n_kept = int(keep.sum())
    group = n_kept - np.cumsum(keep[::-1])[::-1]  # the index, among the kept, of each sample's time
    ticks = np.zeros(n_kept, dtype=bool)
    np.logical_or.at(ticks, group, np.asarray(flags, dtype=bool))
    t, s = t[keep], s[keep]
    lab = tuple(np.asarray(labels, dtype=object)[keep].tolist())
    if world.robot.is_unicycle:
        return Trajectory(t, s[:, :2], lab, ex.events, s[:, 2], ticks=ticks)
    return Trajectory(t, s, lab, ex.events, None, ticks=ticks)


def _statistics(world: World, traj: Trajectory) -> tuple[float, str | None, float]:
    """The least clearance of the body's surface to the obstacles (and which), and the peak speed."""
    names = tuple(world.obstacles)
    if names:
        c = np.array([world.ball(o).center for o in names], dtype=float)
        r = np.array([world.ball(o).radius for o in names], dtype=float)
        cl = np.linalg.norm(traj.x[:, None, :] - c, axis=-1) - r - world.robot.radius
        i_t, i_o = np.unravel_index(np.argmin(cl), cl.shape)
        min_cl, nearest = float(cl[i_t, i_o]), names[int(i_o)]
    else:
        min_cl, nearest = math.inf, None
    dt = np.diff(traj.t)
    speed = np.linalg.norm(np.diff(traj.x, axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
    return min_cl, nearest, float(np.max(speed)) if len(speed) else 0.0
