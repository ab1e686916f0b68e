"""The executor: a plan run in a robot's own control loop, one tick at a time.

Responsibility: ``Plan, World → Executor``; ``step(t, state) → Command``. Each tick hands it the pose
as measured (late, noisy) and the time it was measured; it returns the velocity command to hold until
the next tick, the mode, the events τᵢ fired, the status and why. The hybrid execution is the one
every engine shares (:mod:`mitlnav.control.modes`: entry, guards, exits, the legs of a routed reach);
what this module adds is what a sampled loop needs (docs/robot.md, docs/numerics.md §8):

* **prediction** — the pose is ``latency`` old when it arrives and the command takes effect later
  still: the executor carries the pose forward, through the commands still in flight and the base's
  response (:class:`~mitlnav.control.plant.Base`), to the time its command will apply, and runs the
  guards there;
* **laws for a held command** — u_γ (eq. 15) with its gain frozen over the period and the error's
  exact decay e^{−g·h} over it (it never carries the robot past its goal); the circle task steps along its circle (a chord), the finite-time law
  (Section V) by its exact flow over the period; a reach's guard fires on the predicted point, and a
  command that would carry the robot through its goal's ball in one period is shortened to end
  inside it;
* **per-tick safety** — the held command is projected so that, for every set the mode avoids and the
  workspace, neither the period's motion nor the base's momentum after it can carry the controlled
  point into the set grown by the body, the margin and the loop's allowance (a discrete-time
  barrier on the predicted motion);
* **deadlines budgeted** for one period and the latency: u_γ aims to arrive that much earlier.

numpy only (no scipy); deterministic; the whole state is a :class:`Fleet` of one start plus the
command history, inspectable and restorable (:meth:`Executor.snapshot`, :meth:`Executor.restore`).
Ticks may come late or irregularly (the command's design assumes the longest recent period); a tick
at a time already seen, or before it, is refused.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mitlnav.control.fields import Attract, CircleTask, ConvergeTask, Field, HoldTask, Repel, Sum
from mitlnav.control.fleet import CHECK_PERIOD, TASK_CIRCLE, TASK_CONVERGE, Fleet, Status
from mitlnav.control.flows import ModeRun, initial_heading
from mitlnav.control.modes import TIME_LIMIT, Reach, Rule, Wait, enter_all, rules
from mitlnav.control.plant import Base, arc_step
from mitlnav.control.robots import SPEED_HEADROOM, Unicycle, kinematics
from mitlnav.errors import MitlError
from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.trajectory import Trajectory
from mitlnav.world.inflate import switch_delay
from mitlnav.world.model import World

if TYPE_CHECKING:
    from mitlnav.plan.result import Plan

__all__ = [
    "Executor",
    "Command",
    "ExecutorError",
    "ExecutorState",
    "RunStatus",
    "start_state",
    "at_switches",
    "mode_at",
]

Array = NDArray[np.float64]
RunStatus = Literal["running", "done", "violated"]

#: The midpoint rule for u_β is used while half a period's motion is at most this share of the distance
#: to the nearest repelled set (:meth:`Executor._midpoint`).
MIDPOINT_SHARE = 0.25

#: The most substeps :meth:`Executor._flow_chord` takes over one period.
FLOW_SUBSTEPS = 4000

#: The least distance scale of a substep of :meth:`Executor._flow_chord` (m): a substep moves the point at
#: most a twentieth of its distance to the nearest set's surface or shell edge, and never less than a
#: twentieth of this -- small enough that no substep crosses a surface where u_β jumps (inside an
#: avoided set it ejects the point at up to 10¹² m/s), large enough to end on a surface.
FLOW_FLOOR = 1e-9

#: The period the first command is designed for when the world names no ``control_rate`` and no second
#: tick has come yet (20 Hz, ROS 2 Nav2's controller_frequency): a conservative guess, replaced at once.
FIRST_PERIOD = 0.05

#: The command is designed for the longest of this many recent periods (and the world's own period).
RECENT = 8

#: How many ticks of predicted states a mode keeps to locate its clock's bound on.
TRAIL = 4

#: The barrier's rate: each period the motion may use at most this share of a set's clearance.
BARRIER = 0.5

_I0 = np.zeros(1, dtype=np.int64)

#: Which guard wins when several hold at one tick: a collision or the workspace first, then the goal.
_GUARD_ORDER = {"collision": 0, "workspace": 1, "enter": 2, "funnel": 3, "check": 4}

#: Two times closer than this (s) are one (a switch at a sample's time adds no sample).
_TIE = 1e-9


class ExecutorError(MitlError):
    """A tick the executor cannot take: a time already seen or earlier, a state of the wrong shape or
    not finite, a start the plan cannot be flown from."""


@dataclass(frozen=True)
class Command:
    """What to do until the next tick.

    ``u``: the velocity to hold — the body's velocity vector for the single integrator, (v, ω) for
    the unicycle (also as :attr:`v` and :attr:`omega`); ``mode``: the mode (a leg of a routed reach:
    ``reach:A@2``); ``events``: the τᵢ fired at this tick, with their times; ``status``:
    ``running``, ``done`` (every task completed: hold still) or ``violated`` (with ``reason``); ``v`` and
    ``omega``: the unicycle's forward speed and turn rate (None for the single integrator); ``xi``:
    u_γ's funnel ξ = ‖x − x_d‖²/ρ(t) (eq. 10) at the predicted point, ``None`` outside a reach;
    ``clearance``: the body's surface to the nearest set the mode avoids (or obstacle), at the
    predicted pose (m); ``t``: the mission time the command applies from (the tick's time plus the
    latency); ``since``: the mission time the mode began — the automaton switches at the instant it
    locates between two ticks (a region's entry, a clock's bound), at or before ``t``. A log of the run
    labels its samples with the mode from ``since`` on (:meth:`Executor.mode_at`), as the task atoms'
    semantics reads the modes.
    """

    u: tuple[float, ...]
    mode: str
    events: dict[str, float]
    status: RunStatus
    reason: str
    xi: float | None
    clearance: float
    t: float = 0.0
    v: float | None = None
    omega: float | None = None
    since: float = 0.0


@dataclass(frozen=True)
class ExecutorState:
    """Everything an executor carries between ticks (a deep copy): restore it with
    :meth:`Executor.restore`. ``fleet`` holds the mode, the phase of its field, the τᵢ, the route and
    the timeline; ``history`` the commands issued (mission time they apply from, command); ``t_last``
    the last tick's mission time; ``base_velocity`` the base's velocity the executor's model predicts
    (at mission time ``t_velocity``); ``guards`` the current mode's guard values and predicted state at
    the last tick, ``trail`` the predicted states of the last ticks (a switch is located between
    ticks); ``guess`` u_β's value at the last tick's midpoint, which places this tick's."""

    fleet: Fleet | None
    history: tuple[tuple[float, tuple[float, ...]], ...]
    t_last: float | None
    start_time: float | None
    base_velocity: tuple[float, ...] | None
    period: float
    t_velocity: float | None = None
    guards: tuple[tuple[int, int, int], float, tuple[float, ...], tuple[float, ...]] | None = None
    trail: tuple[tuple[tuple[int, int, int], float, tuple[float, ...]], ...] = ()
    recent: tuple[float, ...] = ()
    guess: tuple[float | None, tuple[Any, ...] | None, tuple[float, ...]] | None = None


class Executor:
    """A plan flown by a robot's own control loop (see the module docstring).

    Parameters
    ----------
    plan : Plan or HybridAutomaton
        What to fly (``api.plan(spec, world)``; its automaton's reaches are routed from the robot's
        state as they are entered).
    world : World
        The world the plan was made for; its ``robot:`` gives the model (single integrator or
        unicycle), the speed limit, and the loop: ``control_rate``, ``latency``,
        ``localization_noise``, ``response_time``, ``max_accel`` (docs/robot.md).
    start_time : float, optional
        The clock reading of mission time 0 (a ROS stamp, say); by default the first tick's time.

    Example
    -------
    A loop that holds each command for a period (the robot's own loop would read its odometry)::

        ex = Executor(plan, world)
        x, t = np.array(world.start), 0.0
        while True:
            cmd = ex.step(t, x)
            if cmd.status != "running":
                break
            x = x + np.array(cmd.u) / world.robot.control_rate
            t += 1.0 / world.robot.control_rate
    """

    def __init__(
        self, plan: Plan | HybridAutomaton, world: World, *, start_time: float | None = None
    ) -> None:
        self._h = plan if isinstance(plan, HybridAutomaton) else plan.automaton
        self._world = world
        self._robot = kinematics(world.robot, world.dimension)
        self._unicycle = isinstance(self._robot, Unicycle)
        self._base = Base.of(world.robot)
        self._rate_period = world.robot.period
        self._latency = world.robot.latency
        self._limit = None if world.robot.max_speed is None else SPEED_HEADROOM * world.robot.max_speed
        # the base's response as the command design sees it: its first-order lag τ, and the distance it
        # needs to stop from speed v, at most v·(τ + v_max/(2a)) with an acceleration limit a
        # (docs/numerics.md §8)
        r = world.robot
        brake_a = 0.5 * r.max_speed / r.max_accel if r.max_accel is not None and r.max_speed else 0.0
        self._tau = r.response_time
        self._brake = r.response_time + brake_a
        self._fleet: Fleet | None = None
        self._rules: dict[int, Rule] = {}
        self._history: list[tuple[float, Array]] = []
        self._t_last: float | None = None
        self._start_time = start_time
        self._vel: Array | None = None
        self._t_vel: float | None = None
        self._period = self._rate_period
        self._recent: list[float] = []  # the last periods (the command is designed for their longest)
        self._field_key: tuple[Any, ...] | None = None
        self._field: Field | None = None
        self._n_ticks = 0  # ticks taken (a per-tick cache's key)
        self._field_tick = -1
        self._near: tuple[Array, Array] | None = None  # this tick: the point's offsets to the mode's sets
        self._n_events = 0  # switches that set a τ (to find the ones fired at a tick)
        # this tick: the mode's entry (mission time, state) where it was located between the ticks
        self._entry: tuple[float, Array] | None = None
        self._flown = False  # this tick's law is the continuous flow's chord (a stiff u_β)
        # u_β's value at the last tick's midpoint (its tick, its field's key): places this tick's
        # midpoint (the tick's mission time, the field's key, the value)
        self._guess: tuple[float | None, tuple[Any, ...] | None, tuple[float, ...]] | None = None
        self._prev_m: float | None = None  # the last tick's mission time, at this tick
        self._seen: dict[str, float] = {}
        # the mode (q, label, epoch), the time, its guard values and the predicted state at the last tick
        self._guards: tuple[tuple[int, int, int], float, tuple[float, ...], tuple[float, ...]] | None = None
        # the predicted states of the last few ticks, with their mode (a clock's bound is located on them)
        self._trail: list[tuple[tuple[int, int, int], float, tuple[float, ...]]] = []
        self._sets: dict[int, tuple[Array, Array, Array]] = {}
        self._names: dict[int, tuple[str, ...]] = {}  # per mode: its guards' names
        self._slots: dict[int, tuple[int | None, int | None]] = {}  # per mode: funnel, collision guards
        self._flat: dict[
            int, list[tuple[float, float, float]]
        ] = {}  # per mode: 2-D avoided sets, grown  # per mode: avoided columns, their balls

    # -- the public state ------------------------------------------------------------------------------
    @property
    def fleet(self) -> Fleet | None:
        """The per-start state of the hybrid execution (None before the first tick)."""
        return self._fleet

    @property
    def mode(self) -> str:
        f = self._fleet
        return self._h.initial if f is None else f.labels[int(f.label[0])]

    @property
    def events(self) -> dict[str, float]:
        return {} if self._fleet is None else self._fleet.events_of(0)

    @property
    def status(self) -> RunStatus:
        f = self._fleet
        if f is None or f.status[0] != Status.OVER:
            return "running"
        return "done" if f.names[int(f.q[0])] == "done" and f.outcome[0] == "done" else "violated"

    @property
    def timeline(self) -> tuple[ModeRun, ...]:
        """The modes flown so far (name, start, end, the τ set, why it ended), the current one last,
        open (``end`` = the last tick's mission time); switch instants as the executor located them."""
        f = self._fleet
        if f is None:
            return ()
        runs = list(f.timeline[0])
        if f.status[0] != Status.OVER:
            now = float(f.t[0])
            runs.append(ModeRun(self.mode, float(f.mode_t0[0]), max(now, float(f.mode_t0[0])), None, ""))
        return tuple(runs)

    def mode_at(self, t: float) -> str:
        """The automaton's mode at clock time ``t`` (the loop's clock, as :meth:`step` takes it): the
        label of a log's sample at ``t`` (a zero-length mode labels nothing)."""
        return mode_at(self.timeline, float(t) - (self._start_time or 0.0)) if self._fleet else self.mode

    def trajectory(self, t: ArrayLike, x: ArrayLike) -> Trajectory:
        """A log of this run — the loop's clock times ``t`` and the body's poses ``x`` (shape (T, n),
        or (T, 3) (x, y, θ) for a unicycle) — as a :class:`~mitlnav.trajectory.Trajectory` to check:
        a sample added at each switch the executor located between two ticks, each sample labelled
        with the automaton's mode, the events τᵢ attached."""
        t0 = self._start_time or 0.0
        tt = np.asarray(t, dtype=float).reshape(-1) - t0
        xx = np.asarray(x, dtype=float).reshape(tt.size, -1)
        runs = self.timeline
        ts, xs, _ = at_switches(tt, xx, [False] * tt.size, runs, self._unicycle)
        labels = tuple(mode_at(runs, v) for v in ts)
        arr = np.asarray(xs, dtype=float)
        if self._unicycle:
            return Trajectory(np.asarray(ts) + t0, arr[:, :2], labels, self.events, arr[:, 2], origin=0.0)
        return Trajectory(np.asarray(ts) + t0, arr, labels, self.events)

    def snapshot(self) -> ExecutorState:
        """A deep copy of the whole state (restore it with :meth:`restore`)."""
        return ExecutorState(
            copy.deepcopy(self._fleet),
            tuple((t, tuple(float(v) for v in u)) for t, u in self._history),
            self._t_last,
            self._start_time,
            None if self._vel is None else tuple(float(v) for v in self._vel),
            self._period,
            self._t_vel,
            self._guards,
            tuple(self._trail),
            tuple(self._recent),
            self._guess,
        )

    def restore(self, state: ExecutorState) -> None:
        """Continue from ``state`` (of this plan and world)."""
        self._fleet = copy.deepcopy(state.fleet)
        self._rules = rules(self._fleet) if self._fleet is not None else {}
        self._history = [(t, np.array(u, dtype=float)) for t, u in state.history]
        self._t_last = state.t_last
        self._start_time = state.start_time
        self._vel = None if state.base_velocity is None else np.array(state.base_velocity, dtype=float)
        self._period = state.period
        self._t_vel = state.t_velocity
        self._guards = state.guards
        self._trail = list(state.trail)
        self._recent = list(state.recent)
        self._guess = state.guess
        self._field_key = None
        self._field_tick = -1
        self._sets = {}
        self._names = {}
        self._slots = {}
        self._flat = {}
        self._seen = {} if self._fleet is None else self._fleet.events_of(0)

    # -- one tick ---------------------------------------------------------------------------------------
    def step(self, t: float, state: ArrayLike) -> Command:
        """The command for the pose ``state`` measured at clock time ``t``.

        ``state``: the position (single integrator, shape (n,)) or (x, y, θ) (unicycle). Raises
        :class:`ExecutorError` for a time not later than the last tick's, a state of the wrong shape
        or not finite.
        """
        s = self._checked(t, state)
        self._n_ticks += 1
        self._near = None
        self._entry = None
        t = float(t)
        if self._start_time is None:
            self._start_time = t
        m = t - self._start_time
        self._prev_m = self._t_last
        if self._t_last is not None:
            dt = m - self._t_last
            self._recent = [*self._recent[-(RECENT - 1) :], dt]
            self._period = max(self._rate_period, *self._recent)
        self._t_last = m
        ta = m + self._latency
        if self._fleet is None:
            self._begin(s, m)
        f = self._fleet
        assert f is not None
        s_hat, v_hat = self._predict(s, m, ta)
        f.t[0], f.y[0] = ta, s_hat
        before = self._n_events
        self._advance(ta, s_hat)
        fired: dict[str, float] = {}
        if self._n_events != before:  # a τ was set at this tick
            fired = {k: v for k, v in f.events_of(0).items() if k not in self._seen}
            self._seen.update(fired)
        u = self._command(ta, s_hat, v_hat) if f.status[0] != Status.OVER else self._stop()
        self._history.append((ta, u))
        # keep the commands still needed: the one in effect at this tick's measurement, and after
        keep = 0
        for k, (t_k, _) in enumerate(self._history):
            if t_k <= m:
                keep = k
        if keep:
            del self._history[:keep]
        return self._report(u, fired, ta, s_hat)

    def _checked(self, t: float, state: ArrayLike) -> Array:
        try:
            tf = float(t)
        except (TypeError, ValueError):
            raise ExecutorError(f"the tick's time {t!r} is not a number") from None
        if not math.isfinite(tf):
            raise ExecutorError(f"the tick's time {tf!r} is not finite")
        if self._t_last is not None and self._start_time is not None:
            m = tf - self._start_time
            if m == self._t_last:
                raise ExecutorError(
                    f"a tick at t = {tf!r} again: a repeated time (the pose must be newer than the last one)"
                )
            if m < self._t_last:
                raise ExecutorError(
                    f"time went backwards: a tick at t = {tf!r} after one at t = {self._t_last + self._start_time!r}"
                )
        s = np.asarray(state, dtype=float).reshape(-1)
        want = self._robot.state_size
        if s.shape != (want,) or not all(math.isfinite(v) for v in s.tolist()):
            what = "(x, y, θ)" if self._unicycle else f"a point of R^{self._world.dimension}"
            raise ExecutorError(f"the state {np.asarray(state).tolist()} is not {what} with finite values")
        return s

    def _begin(self, s: Array, m: float) -> None:
        w = self._world
        f = Fleet(self._h, w, s[None, :], math.inf, check_period=CHECK_PERIOD)
        f.t[0] = m
        f.deadline_budget = switch_delay(self._world.robot)
        self._fleet = f
        self._rules = rules(f)
        self._vel = np.zeros(2 if self._unicycle else w.dimension)

    # -- prediction ------------------------------------------------------------------------------------
    def _command_at(self, t: float) -> Array:
        """The command applied at mission time t (zero before the first)."""
        for ta, u in reversed(self._history):
            if ta <= t:
                return u
        return np.zeros(2 if self._unicycle else self._world.dimension)

    def _carry(self, x: Array, vel: Array, a: float, b: float) -> tuple[Array, Array]:
        """The state and base velocity carried from ``a`` to ``b`` under the commands issued, split
        where each takes over (the executor's model of the plant, without the disturbance)."""
        cuts = [a] + [t_k for t_k, _ in self._history if a < t_k < b] + [b]
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            x, vel = self._base.advance(x, vel, self._command_at(lo), lo, hi - lo)
        return x, vel

    def _predict(self, s: Array, m: float, ta: float) -> tuple[Array, Array]:
        """The state and base velocity at ``ta``, from the state measured at ``m`` and the commands in
        flight; the base's velocity at ``m`` is its model's (the pose does not measure it)."""
        zero = np.zeros(2 if self._unicycle else self._world.dimension)
        if self._base.ideal and ta == m:  # no latency, no lag: the pose is the state the command acts on
            return s, self._command_at(m)
        if self._base.ideal:
            vel = self._command_at(m)
        else:  # the base's velocity at this measurement: its model, carried on from the last one's
            vel = self._vel if self._vel is not None else zero
            if self._t_vel is not None and m > self._t_vel:
                _, vel = self._carry(s, vel, self._t_vel, m)
            self._vel, self._t_vel = vel, m
        return self._carry(s.copy(), vel, m, ta)

    # -- the hybrid execution -----------------------------------------------------------------------------
    def _advance(self, ta: float, s_hat: Array) -> None:
        """Apply the modes' rules at the predicted state: entries, then the first guard that holds (a
        collision or leaving the workspace first, then the reach's guard, the funnel, the route's
        check; the time bound when it has passed), repeatedly — a guard already true moves on at once.

        A region's entry and a clock's bound are located between the last tick and this one, as an
        integrator locates its events: the switch (its τ, the next mode's entry: u_γ's phase, the route)
        happens at that instant and at the state there, interpolated along the held segment; the next
        mode's guards are then checked at the crossing and at this tick. A switch the two ticks do not
        bracket (a mode entered at this tick, a collision, a deadline) happens at the tick."""
        f = self._fleet
        assert f is not None
        last = self._guards
        located = False
        entry: tuple[float, Array] | None = None
        try:
            for _ in range(256):
                if f.status[0] != Status.RUN:
                    enter_all(f, self._rules, jump_static=False)
                    self._n_events += 1
                if f.status[0] == Status.OVER:
                    return
                rule = self._rules[int(f.q[0])]
                what = self._fired(rule, float(f.t[0]), record=not located)
                if what is None:
                    if not located:
                        return
                    f.t[0], f.y[0] = ta, s_hat  # the new mode from the crossing on: now at this tick
                    located = False
                    continue
                if not located:
                    at = self._crossing(rule, what, last, ta)
                    if at is not None:
                        f.t[0], f.y[0] = at
                        located = True
                entry = (float(f.t[0]), f.y[0].copy()) if located else None
                last = None
                rule.leave(_I0, what)
                self._n_events += 1
            raise ExecutorError(f"mode {self.mode}: more than 256 switches at one tick (t = {ta:.6g} s)")
        finally:
            self._entry = entry
            f.t[0], f.y[0] = ta, s_hat
            key = (int(f.q[0]), int(f.label[0]), int(f.epoch[0]))
            self._trail = [*self._trail[-(TRAIL - 1) :], (key, ta, tuple(s_hat.tolist()))]

    def _crossing(
        self,
        rule: Rule,
        what: int,
        last: tuple[tuple[int, int, int], float, tuple[float, ...], tuple[float, ...]] | None,
        ta: float,
    ) -> tuple[float, Array] | None:
        """Where between the last tick and this one the guard ``what`` of the current mode was met: a
        region's (or via-point's) entry where its value, linear between the two ticks' predicted states,
        crosses zero (exact to O(h²) on the held segment); a task's or wait's clock at its bound. None
        when the two ticks do not bracket it in this mode."""
        f = self._fleet
        assert f is not None
        key = (int(f.q[0]), int(f.label[0]), int(f.epoch[0]))
        clock = isinstance(rule, Wait) or rule.mode.kind == "task"
        if what == TIME_LIMIT:
            return self._on_trail(key, float(f.t_bound[0]), ta) if clock else None
        if last is None or last[0] != key or self._guards is None:
            return None
        values = self._guards[2]
        t0 = last[1]
        if not t0 < ta:
            return None
        if rule.guards[what].name == "enter":
            v0, v1 = last[2][what], values[what]
            if not (math.isfinite(v0) and math.isfinite(v1) and v0 != v1):
                return None
            frac = v0 / (v0 - v1)
        else:
            return None
        if not 0.0 <= frac < 1.0:
            return None
        x0, x1 = np.asarray(last[3]), f.y[0]
        d = x1 - x0
        if self._unicycle:  # the heading the short way round
            d[2] = math.remainder(float(d[2]), math.tau)
        x = x0 + frac * d
        return t0 + frac * (ta - t0), x

    def _on_trail(self, key: tuple[int, int, int], at: float, ta: float) -> tuple[float, Array] | None:
        """The state at mission time ``at`` on the trail of the current mode's predicted states (this
        tick's included), linear between the two ticks around it; None when the trail does not reach."""
        f = self._fleet
        assert f is not None
        pts = [(t, np.asarray(x)) for k, t, x in self._trail if k == key and t < ta]
        pts.append((ta, f.y[0].copy()))
        for (t0, x0), (t1, x1) in zip(pts[:-1], pts[1:], strict=False):
            if t0 <= at < t1:
                d = x1 - x0
                if self._unicycle:  # the heading the short way round
                    d[2] = math.remainder(float(d[2]), math.tau)
                frac = (at - t0) / (t1 - t0)
                return at, x0 + frac * d
        return None

    def _fired(self, rule: Rule, ta: float, *, record: bool = True) -> int | None:
        f = self._fleet
        assert f is not None
        bound = float(f.t_bound[0])
        clock = isinstance(rule, Wait) or rule.mode.kind == "task"
        if (clock and ta >= bound) or (not clock and ta > bound):
            return TIME_LIMIT
        tt = np.array([ta])
        if self._unicycle:
            views = {"point": f.point(f.y[:1]), "centre": f.centre(f.y[:1])}
            lists = {k: v[0].tolist() for k, v in views.items()}
        else:  # the point is the centre
            y = f.y[:1]
            views = {"point": y, "centre": y}
            here = y[0].tolist()
            lists = {"point": here, "centre": here}
        key = (int(f.q[0]), int(f.label[0]), int(f.epoch[0]))
        # a guard that falls (a collision, the workspace, the funnel, the route's check) fires where it is
        # seen to cross zero between two ticks of the mode, as an integrator's event: one already at or
        # below zero when the mode began (a start inside an avoided set) does not end it -- the verdict
        # judges that, as it does for every engine; a goal's guard fires whenever it holds
        prev = self._guards[2] if self._guards is not None and self._guards[0] == key else None
        hit: tuple[int, int] | None = None
        values: list[float] = []
        for k, g in enumerate(rule.guards):
            v = g.one(0, ta, lists[g.on]) if g.one is not None else float(g.g(_I0, tt, views[g.on])[0])
            values.append(v)
            if (g.direction > 0 and v >= 0.0) or (
                g.direction < 0 and v <= 0.0 and prev is not None and prev[k] > 0.0
            ):
                rank = _GUARD_ORDER.get(g.name, 5)
                if hit is None or rank < hit[0]:
                    hit = (rank, k)
        if record:
            self._guards = (key, ta, tuple(values), tuple(f.y[0].tolist()))
        return None if hit is None else hit[1]

    # -- the held command ---------------------------------------------------------------------------------
    def _stop(self) -> Array:
        return np.zeros(2 if self._unicycle else self._world.dimension)

    def _field_of_mode(self) -> Field:
        f = self._fleet
        assert f is not None
        if self._field_tick == self._n_ticks and self._field is not None:  # already looked up at this tick
            return self._field
        self._field_tick = self._n_ticks
        key = (
            int(f.q[0]),
            int(f.label[0]),
            float(f.t0[0]),
            tuple(f.att_c[0]),
            float(f.circ_r[0]),
            float(f.delta[0]),
        )
        if key != self._field_key or self._field is None:
            self._field, self._field_key = f.field_of(0), key
        return self._field

    def _command(self, ta: float, s: Array, vel: Array) -> Array:
        """The command to hold (see the module docstring): the mode's law for a held command at the
        predicted point over the horizon h + τ (the period and the base's lag), the command whose lagged
        response covers that motion, saturated, made safe for the period, mapped to (v, ω) for a unicycle."""
        f = self._fleet
        assert f is not None
        rule = self._rules[int(f.q[0])]
        self._flown = False
        p = f.point(s[None, :])[0]
        h = self._period if self._period > 0.0 else FIRST_PERIOD  # before a second tick: not known
        v0 = self._point_velocity(s, vel)
        tau = self._tau
        horizon = h + tau
        entry = self._entry
        if entry is not None and entry[0] < ta:
            # the mode began between the ticks, where the robot still flew the last mode's command: the
            # command ends where the mode's motion from its entry would be (the continuous run's state
            # at the period's end), not where it would carry the robot from here -- the zero-order
            # hold's lag at the switch, up to a period of the two modes' velocity difference, is made
            # up over one period instead of leaving the rest of the mode a period behind
            t_sw, p_sw = entry[0], f.point(entry[1][None, :])[0]
            span = ta + horizon - t_sw
            motion = np.zeros_like(p) if isinstance(rule, Wait) else self._law(rule, t_sw, p_sw, span) * span
            u = (p_sw + motion - p) / horizon
        elif isinstance(rule, Wait):
            u = np.zeros_like(p)
        else:
            u = self._law(rule, ta, p, horizon)
        lag = tau * -math.expm1(-horizon / tau) if tau > 0.0 else 0.0
        if self._unicycle:
            # the point's motion over the horizon as held (v, ω), then the command whose lagged response
            # covers it (the base lags in v and ω), then the period's safety
            u = self._saturated(self._safe(self._saturated(u), p, v0, h))
            vw = self._wheels(s, u, horizon)
            if lag > 0.0:
                vw = (vw * horizon - lag * vel) / (horizon - lag)
                vw = self._wheels_limits(vw)
            return self._arc_safe(s, vw, h)
        if lag > 0.0:  # the base covers A·v0 + B·u over the horizon: the command that makes it u·H
            u = (u * horizon - lag * v0) / (horizon - lag)
        u = self._saturated(u)
        if self._flown and lag == 0.0 and self._brake == 0.0 and self._chord_clear(p, u * h):
            # the continuous flow's chord (a stiff u_β, e.g. a start inside an avoided set), whose straight
            # segment stays out of every set the mode avoids: the linear barrier, which lets a period
            # close only a share of a clearance, would hold the robot back from the continuous path
            return u
        return self._safe(u, p, v0, h)

    def _chord_clear(self, p: Array, d: Array) -> bool:
        """Whether the segment p → p + d keeps out of every grown set the mode avoids (out of one the
        point is inside, it must end farther out) and inside the shrunk workspace."""
        f = self._fleet
        assert f is not None
        centres, grown, _ = self._mode_sets()
        end = p + d
        dd = float(d @ d)
        for c, g in zip(centres, grown.tolist(), strict=True):
            c0 = _norm(p - c) - g
            if c0 < 0.0:
                if _norm(end - c) - g < c0:
                    return False
                continue
            s = 0.0 if dd == 0.0 else min(max(float((c - p) @ d) / dd, 0.0), 1.0)
            if _norm(p + s * d - c) < g:
                return False
        r_w = f.grown.workspace_radius
        r0, r1 = _norm(p), _norm(end)
        return r1 <= r_w or r1 <= r0

    def _saturated(self, u: Array) -> Array:
        """u·min(1, ū/‖u‖): the speed limit, keeping the direction."""
        if self._limit is not None:
            norm = _norm(u)
            if norm > self._limit:
                return u * (self._limit / norm)
        return u

    def _wheels_limits(self, vw: Array) -> Array:
        """(v, ω) within |v| ≤ ū and |ω| ≤ max_turn_rate, both scaled down together."""
        rob = self._robot
        assert isinstance(rob, Unicycle)
        k = 1.0
        if self._limit is not None and abs(float(vw[0])) > self._limit:
            k = self._limit / abs(float(vw[0]))
        if rob.max_turn_rate is not None and abs(float(vw[1])) * k > rob.max_turn_rate:
            k = rob.max_turn_rate / abs(float(vw[1]))
        out: Array = vw * k
        return out

    def _point_velocity(self, s: Array, vel: Array) -> Array:
        """The controlled point's velocity for the base's velocity ``vel`` (a unicycle's (v, ω): ṗ =
        R(θ)·(v, ℓω))."""
        if not self._unicycle:
            return vel
        rob = self._robot
        assert isinstance(rob, Unicycle)
        c, st = math.cos(float(s[2])), math.sin(float(s[2]))
        v, om = float(vel[0]), float(vel[1]) * rob.lookahead
        return np.array((v * c - om * st, v * st + om * c))

    def _law(self, rule: Rule, ta: float, p: Array, h: float) -> Array:
        """The mode's law at point p as the mean velocity over ``h`` seconds from ``ta`` (the motion
        each part asks for over that time, over h)."""
        f = self._fleet
        assert f is not None
        field = self._field_of_mode()
        parts = field.fields if isinstance(field, Sum) else (field,)
        qi = int(f.q[0])
        u = np.zeros_like(p)
        rest: list[Field] = []
        for part in parts:
            if isinstance(part, Attract):
                u = u + self._attract_step(part, ta, p, h)
            elif isinstance(part, CircleTask) and f.task_code[qi] == TASK_CIRCLE:
                u = u + self._circle_step(part, p, h)
            elif isinstance(part, ConvergeTask) and f.task_code[qi] == TASK_CONVERGE:
                u = u + self._converge_step(part, p, h)
            else:
                rest.append(part)
        if rest:
            g = self._guess
            fresh = g is not None and g[0] == self._prev_m and g[1] == self._field_key
            guess = np.array(g[2]) if g is not None and fresh else None
            part_rest = self._midpoint(rest, u, ta, p, h, guess)
            self._guess = (
                None if part_rest is None else (self._t_last, self._field_key, tuple(part_rest.tolist()))
            )
            if part_rest is None:  # u_β stiff over the period: the continuous field's own flow
                u = self._flow_chord(field, ta, p, h)
                self._flown = True
            else:
                u = u + part_rest
        if isinstance(rule, Reach):
            u = self._into_goal(u, p, h)
        return u

    @staticmethod
    def _midpoint(
        parts: list[Field], u_exact: Array, ta: float, p: Array, h: float, guess: Array | None = None
    ) -> Array | None:
        """The parts with no exact flow (u_β, eqs. 29–32; a hold's zero) over a held period: at the
        period's midpoint, where the motion at p puts the point half a period on (second order in h: the
        value at p alone is first order, and u_β's 1/d growth makes its constant large in a δ-shell).
        Used where half a period's motion is small against the distance to the nearest repelled set
        (the scale on which u_β varies); farther out, or at a slow rate, the value at p: an explicit
        midpoint across a stiff shell is no better than Euler, and the barrier guards the period.

        u_β is zero outside its δ-shells, so its flow never carries the point farther than out of the
        shell it is in. Where the held value would (deep in a shell, or inside an avoided set, where u_β
        is stiff — 1/d — and would throw the robot across the workspace in one period), None: the
        caller flies the continuous field's flow over the period instead (:meth:`_flow_chord`).

        ``guess``: these parts' value at the last tick's midpoint, in the same field. The midpoint
        need only be placed to O(h²) for the rule to stay second order, so the guess (O(h) off the
        value at p) places it, and the parts are evaluated once, at the midpoint (or at p)."""
        repels = [part for part in parts if isinstance(part, Repel)]
        only_repel = len(repels) == len(parts) or all(isinstance(part, Repel | HoldTask) for part in parts)
        gap = min((part.shell_gap(p) for part in repels), default=math.inf)
        if only_repel and gap > 0.0 and gap > 0.5 * h * _norm(u_exact):
            # outside every δ-shell while the period's first half stays outside them all: u_β = 0
            return np.zeros_like(p)
        if guess is None:
            u0 = parts[0](ta, p)
            for part in parts[1:]:
                u0 = u0 + part(ta, p)
        else:
            u0 = guess
        half = 0.5 * h * (u_exact + u0)
        scale = min((float(part.clearance(p)) for part in repels if part.radii.size), default=math.inf)
        out: Array = u0
        if _norm(half) > MIDPOINT_SHARE * scale and guess is not None:  # the value at p after all
            out = parts[0](ta, p)
            for part in parts[1:]:
                out = out + part(ta, p)
        elif _norm(half) <= MIDPOINT_SHARE * scale:
            q, tm = p + half, ta + 0.5 * h
            out = parts[0](tm, q)
            for part in parts[1:]:
                out = out + part(tm, q)
        if only_repel and gap < 0.0 and _norm(out) * h > -gap:
            return None
        return out

    @staticmethod
    def _flow_chord(field: Field, ta: float, p: Array, h: float) -> Array:
        """The chord to where the mode's continuous field (eq. 31: u_γ + Σu_β, or the task's) carries
        the point over the period: explicit midpoint substeps, each moving the point at most a twentieth
        of its distance to the nearest δ-shell's edge or set (at least a twentieth of :data:`FLOW_FLOOR`) — a stiff field is crossed
        in small steps of distance, not of time. Used where u_β is stiff over the period (a start inside
        an avoided set); at most 4000 substeps, then the point reached so far."""
        parts = field.fields if isinstance(field, Sum) else (field,)
        repels = [part for part in parts if isinstance(part, Repel) and part.radii.size]
        t, x, end = ta, p.copy(), ta + h
        for _ in range(FLOW_SUBSTEPS):
            if t >= end:
                break
            v = field(t, x)
            speed = _norm(v)
            scale = min((abs(part.shell_gap(x)) for part in repels), default=math.inf)
            scale = min(scale, min((abs(float(part.clearance(x))) for part in repels), default=math.inf))
            dt = end - t
            if speed > 0.0:
                dt = min(dt, max(scale, FLOW_FLOOR) / (20.0 * speed))
            xm = x + 0.5 * dt * v
            x = x + dt * field(t + 0.5 * dt, xm)
            t += dt
        out: Array = (x - p) / h
        return out

    @staticmethod
    def _attract_step(part: Attract, ta: float, p: Array, h: float) -> Array:
        """u_γ (eq. 15) over a held period, as a mean velocity: u_γ = −g·e with its gain g held decays the
        error by exp(−g·h), the continuous law's as h → 0 and never past x_d. The gain is the trapezoid
        of its values at the period's start and where that decay leaves the point (second order in h;
        the start's alone lags a funnel that closes). And the error shrinks at least by
        √(ρ(t + h)/ρ(t)), so that ξ = ‖e‖²/ρ does not grow over the period (the funnel, eq. 10, holds at
        every tick while the speed limit allows)."""
        e = p - part.centre
        ee = float(e @ e)
        if ee == 0.0:
            return np.zeros_like(p)
        g0, rho0 = part.gain(ta, ee)
        g1, rho1 = part.gain(ta + h, ee * math.exp(-2.0 * g0 * h))
        keep = min(math.exp(-0.5 * (g0 + g1) * h), math.sqrt(rho1 / rho0))
        out: Array = -e * ((1.0 - keep) / h)
        return out

    @staticmethod
    def _circle_step(task: CircleTask, p: Array, h: float) -> Array:
        """The circle task over a held period, by the exact flow of its continuous law: in the circle's
        plane ρ̇ = −k_radial(ρ − d_a) and φ̇ = ∓speed/ρ, so ρ(t) = d_a + (ρ₀ − d_a)e^{−k t} and
        φ advances by speed·∫₀ʰ dt/ρ(t) = (speed/d_a)(h + ln(ρ(h)/ρ₀)/k); the part out of the plane
        decays as e^{−k h}. The robot advances along its circle (a chord), not along the tangent; a
        radius error (a pose error, the cap of :meth:`CircleTask.at`) decays as the continuous law's
        does, not at once (with a lagging base and a latency a one-tick correction rings), and the
        angle it sweeps meanwhile is the continuous law's, so the task ends where it would."""
        e = p - task.centre
        a, b = float(e @ task.u1), float(e @ task.u2)
        rho = math.hypot(a, b)
        k = task.k_radial
        decay = math.exp(-k * h)
        off = e - (a * task.u1 + b * task.u2)  # out of the circle's plane (n > 2)
        if rho == 0.0:  # at the centre the law has no tangent: only the out-of-plane part moves
            out0: Array = off * ((decay - 1.0) / h)
            return out0
        radius = task.radius
        rho1 = radius + (rho - radius) * decay
        if radius > 1e-12 * rho:
            sweep = (h + math.log(rho1 / rho) / k) / radius if k > 0.0 else h / radius
        else:  # d_a = 0: ρ(t) = ρ₀e^{−kt}, ∫dt/ρ = (e^{kh} − 1)/(kρ₀)
            sweep = (math.expm1(k * h) / k if k > 0.0 else h) / rho
        sign = 1.0 if task.clockwise else -1.0
        phi1 = math.atan2(b, a) - sign * task.speed * sweep
        target = task.centre + rho1 * (math.cos(phi1) * task.u1 + math.sin(phi1) * task.u2) + off * decay
        out: Array = (target - p) / h
        return out

    @staticmethod
    def _converge_step(task: ConvergeTask, p: Array, h: float) -> Array:
        """The finite-time law over a held period, by its exact flow: ‖e‖ → (√‖e‖ − k·h/2)², at most 0."""
        e = p - task.centre
        d = _norm(e)
        if d == 0.0:
            return np.zeros_like(p)
        root = max(math.sqrt(d) - 0.5 * task.gain * h, 0.0)
        out: Array = (task.centre + e * (root * root / d) - p) / h
        return out

    def _into_goal(self, u: Array, p: Array, h: float) -> Array:
        """A command whose period would carry the point through the guard's ball (and out) is shortened
        to end at the segment's point nearest the ball's centre, inside it: the guard fires next tick."""
        f = self._fleet
        assert f is not None
        c, r = f.guard_c[0], float(f.guard_r[0])
        d = u * h
        dd = float(d @ d)
        if dd == 0.0:
            return u
        cp = c - p
        if float(cp @ cp) >= (r + math.sqrt(dd)) ** 2:  # the period cannot reach the ball
            return u
        s = min(max(float(cp @ d) / dd, 0.0), 1.0)
        near = p + s * d
        if s < 1.0 and _norm(near - c) < r and _norm(p + d - c) >= r:
            return u * s
        return u

    def _far2(self, p: Array, reach: float) -> bool:
        """Whether every set the mode avoids (grown) is farther than ``reach`` from the 2-D point p."""
        f = self._fleet
        assert f is not None
        qi = int(f.q[0])
        flat = self._flat.get(qi)
        if flat is None:
            centres, grown, _ = self._mode_sets()
            flat = self._flat[qi] = [
                (c0, c1, g) for (c0, c1), g in zip(centres.tolist(), grown.tolist(), strict=True)
            ]
        x0, x1 = p.tolist()
        for c0, c1, g in flat:
            d0, d1 = x0 - c0, x1 - c1
            if d0 * d0 + d1 * d1 <= (g + reach) ** 2:
                return False
        return True

    def _guard_slots(self, qi: int) -> tuple[int | None, int | None]:
        """Where mode qi's funnel and collision guards are in its guard list (None: it has none)."""
        got = self._slots.get(qi)
        if got is None:
            names = self._guard_names(qi)
            funnel = names.index("funnel") if "funnel" in names else None
            collision = names.index("collision") if "collision" in names else None
            got = self._slots[qi] = (funnel, collision)
        return got

    def _guard_names(self, qi: int) -> tuple[str, ...]:
        names = self._names.get(qi)
        if names is None:
            names = self._names[qi] = tuple(g.name for g in self._rules[qi].guards)
        return names

    def _mode_sets(self) -> tuple[Array, Array, Array]:
        """The current mode's avoided sets (every obstacle when it avoids none): their centres, grown
        radii and true radii."""
        f = self._fleet
        assert f is not None
        qi = int(f.q[0])
        got = self._sets.get(qi)
        if got is None:
            cols = np.flatnonzero(f.avoid[qi])
            if not cols.size:
                cols = np.array([f.set_index[o] for o in self._world.obstacles], dtype=np.int64)
            got = self._sets[qi] = (f.all_c[cols], f.field_r[cols], f.all_r[cols])
        return got

    def _safe(self, u: Array, p: Array, vel: Array, h: float) -> Array:
        """Project ``u`` so that neither the held period's motion nor the base's momentum after it can
        carry the point into a set the mode avoids (grown by the body, the margin and the loop's
        allowance) or out of the shrunk workspace (docs/numerics.md §8)."""
        f = self._fleet
        assert f is not None
        centres, grown, _ = self._mode_sets()
        tau = self._tau
        if tau > 0.0:
            decay = math.exp(-h / tau)
            A = tau * (1.0 - decay)
        else:
            decay, A = 0.0, 0.0
        B = h - A
        speed = self._limit if self._limit is not None else _norm(u)
        reach = speed * (h * 4.0 + self._brake) + _norm(vel) * A + 1e-9
        rows: list[Array] = []
        rhs: list[float] = []

        def barrier(n: Array, cl: float) -> None:
            # over the period: n·(A·v0 + B·u) ≥ −β·cl; and with the base's stopping distance c·(n·v1)⁻
            # after it, v1 = decay·v0 + (1 − decay)·u: n·(A·v0 + B·u) + c·n·v1 ≥ −β·cl
            nv = float(n @ vel)
            rows.append(n * B)
            rhs.append(-BARRIER * cl - A * nv)
            if self._brake > 0.0:
                rows.append(n * (B + self._brake * (1.0 - decay)))
                rhs.append(-BARRIER * cl - A * nv - self._brake * decay * nv)

        if centres.shape[0] and p.shape[0] == 2 and self._far2(p, reach):
            pass  # every avoided set beyond the period's reach (2-D, in floats): no constraint from them
        elif centres.shape[0]:
            q = p - centres
            dist = np.sqrt(np.einsum("ij,ij->i", q, q))
            self._near = (p, dist)
            cl = dist - grown
            if float(cl.min()) <= reach:
                for j in np.flatnonzero(cl <= reach).tolist():
                    barrier(q[j] / dist[j] if dist[j] > 0.0 else np.eye(p.shape[0])[0], float(cl[j]))
        r_w = f.grown.workspace_radius
        dist0 = math.sqrt(float(p @ p))
        if r_w - dist0 <= reach and dist0 > 0.0:
            barrier(-p / dist0, r_w - dist0)
        if not rows:
            return u
        return _project(u, np.array(rows), np.array(rhs), self._limit)

    def _wheels(self, s: Array, u: Array, h: float) -> Array:
        """The held (v, ω) that carry the unicycle's point ℓ ahead by u·h over the period, exactly.

        With (v, ω) held for h, the point moves by v·h·sinc φ along the heading θ + φ and by 2ℓ·sin φ
        across it, φ = ω·h/2; so for the displacement D, with a and b its components along the heading
        θ and across it, φ = atan2(b, 2ℓ + a) and v = (a·cos φ + b·sin φ)/(h·sinc φ). Where |ω| would
        pass max_turn_rate the displacement is shortened until it does not (the robot slows to turn,
        as robots.Unicycle does), and where |v| would pass the speed limit, likewise."""
        rob = self._robot
        assert isinstance(rob, Unicycle)
        ell = rob.lookahead
        c, st = math.cos(float(s[2])), math.sin(float(s[2]))
        a = (float(u[0]) * c + float(u[1]) * st) * h
        b = (-float(u[0]) * st + float(u[1]) * c) * h
        if rob.max_turn_rate is not None:
            t_max = math.tan(min(0.5 * rob.max_turn_rate * h, 0.5 * math.pi - 1e-9))
            phi = math.atan2(b, 2.0 * ell + a)
            if abs(phi) > 0.5 * rob.max_turn_rate * h:
                den = abs(b) - a * t_max
                lam = 2.0 * ell * t_max / den if den > 0.0 else 1.0
                a, b = a * min(lam, 1.0), b * min(lam, 1.0)
        for _ in range(3):
            phi = math.atan2(b, 2.0 * ell + a)
            sinc = math.sin(phi) / phi if abs(phi) > 1e-12 else 1.0
            v = (a * math.cos(phi) + b * math.sin(phi)) / (h * sinc)
            if self._limit is None or abs(v) <= self._limit * (1.0 + 1e-12):
                break
            k = self._limit / abs(v)
            a, b = a * k, b * k
        return np.array((v, 2.0 * phi / h))

    def _arc_safe(self, s: Array, vw: Array, h: float) -> Array:
        """A unicycle's held (v, ω) moves its body along an arc, not the point's chord the barrier
        checked: where a sample of that arc comes closer to a set the mode avoids (grown by the body,
        the margin and the loop's allowance) than the barrier allows, (v, ω) are scaled down together
        until none does (bisection; standing still is safe)."""
        f = self._fleet
        assert f is not None
        centres, grown, _ = self._mode_sets()
        if not centres.shape[0]:
            return vw
        rob = self._robot
        assert isinstance(rob, Unicycle)
        radii = grown - rob.lookahead  # the body centre stays out of the sets grown without ℓ
        c0 = s[:2]
        now = np.sqrt(np.einsum("ij,ij->i", c0 - centres, c0 - centres)) - radii
        near = now <= (self._limit or float(abs(vw[0]))) * h * 2.0 + 1e-9
        if not near.any():
            return vw
        floor = np.where(now > 0.0, (1.0 - BARRIER) * now, now)[near]
        cn = centres[near]
        rn = radii[near]

        def ok(k: float) -> bool:
            for frac in (0.25, 0.5, 0.75, 1.0):
                c = arc_step(s, float(vw[0]) * k, float(vw[1]) * k, h * frac)[:2]
                if np.any(np.sqrt(np.einsum("ij,ij->i", c - cn, c - cn)) - rn < floor):
                    return False
            return True

        if ok(1.0):
            return vw
        lo, hi = 0.0, 1.0
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        out: Array = vw * lo
        return out

    # -- the report ----------------------------------------------------------------------------------
    def _report(self, u: Array, fired: dict[str, float], ta: float, s: Array) -> Command:
        f = self._fleet
        assert f is not None
        over = f.status[0] == Status.OVER
        xi = None
        clearance = math.inf
        known: dict[str, float] = {}
        rec = self._guards
        qi = int(f.q[0])
        if not over and rec is not None and rec[1] == ta and rec[0] == (qi, int(f.label[0]), int(f.epoch[0])):
            # this tick's guards at this state: ξ from the funnel's, the clearance from the collision's
            i_funnel, i_collision = self._guard_slots(qi)
            if i_funnel is not None:
                known["funnel"] = rec[2][i_funnel]
            if i_collision is not None:
                known["collision"] = rec[2][i_collision]
        if "funnel" in known:
            xi = (1.0 - 1e-9) - known["funnel"]
        elif not over and f.has_att[int(f.q[0])]:
            field = self._field_of_mode()
            for part in field.fields if isinstance(field, Sum) else (field,):
                if isinstance(part, Attract):
                    e = f.point(s[None, :])[0] - part.centre
                    xi = float(e @ e) / part.params.gain_terms(ta - part.t0)[0]
        centres, _, radii = self._mode_sets()
        centre = f.centre(s[None, :])[0]
        if "collision" in known:
            clearance = known["collision"]  # the body's surface to the nearest set the mode avoids
        elif centres.shape[0]:
            near = self._near
            if near is not None and near[0] is not None and np.array_equal(near[0], centre):
                dist = near[1]  # the barrier's distances, from the same point
            else:
                q = centres - centre
                dist = np.sqrt(np.einsum("ij,ij->i", q, q))
            clearance = float(np.min(dist - radii)) - self._world.robot.radius
        status = self.status
        reason = f.reason[0] if status == "violated" else ("every task completed" if status == "done" else "")
        uu = tuple(u.tolist())
        v, om = (uu[0], uu[1]) if self._unicycle else (None, None)
        since = float(f.timeline[0][-1].start) if over and f.timeline[0] else float(f.mode_t0[0])
        return Command(uu, self.mode, fired, status, reason, xi, clearance, ta, v, om, since)


def _norm(v: Array) -> float:
    """‖v‖ (a small vector: a dot product, without np.linalg.norm's overhead)."""
    return math.sqrt(float(v @ v))


def _project(u: Array, a: Array, b: Array, limit: float | None) -> Array:
    """The point nearest ``u`` of {x : a·x ≥ b} (rows of ``a``), then within ‖x‖ ≤ ``limit``.

    A small active-set search: the unconstrained point, then the projection onto each violated
    constraint, then onto each pair's intersection (enough in the plane; in n > 2 the pairs and a
    final sequential pass), keeping the nearest feasible candidate; the origin (feasible whenever every
    b ≤ 0, i.e. outside every grown set) is the fallback.
    """
    tol = 1e-12

    def feasible(x: Array) -> bool:
        return bool(np.all(a @ x >= b - tol * (1.0 + np.abs(b))))

    if feasible(u):
        best = u
    else:
        cands: list[Array] = []
        m = a.shape[0]
        for i in range(m):
            ai = a[i]
            nn = float(ai @ ai)
            if nn > 0.0:
                cands.append(u + max(0.0, (b[i] - float(ai @ u)) / nn) * ai)
        for i in range(m):
            for j in range(i + 1, m):
                M = np.array([a[i], a[j]])
                G = M @ M.T
                if abs(float(np.linalg.det(G))) < 1e-14:
                    continue
                lam = np.linalg.solve(G, np.array([b[i], b[j]]) - M @ u)
                if np.all(lam >= 0.0):
                    cands.append(u + M.T @ lam)
        x = u.copy()
        for _ in range(50):  # a sequential projection (Dykstra-free, converges to a feasible point)
            for i in range(m):
                ai = a[i]
                nn = float(ai @ ai)
                if nn > 0.0 and float(ai @ x) < b[i]:
                    x = x + (b[i] - float(ai @ x)) / nn * ai
            if feasible(x):
                break
        cands.append(x)
        ok = [c for c in cands if feasible(c)]
        best = min(ok, key=lambda c: float(np.sum((c - u) ** 2))) if ok else np.zeros_like(u)
    if limit is not None:
        norm = _norm(best)
        if norm > limit:
            scaled = best * (limit / norm)
            best = scaled if feasible(scaled) else best  # a push out of a set may need the full speed
    return best


def at_switches(
    ts: ArrayLike,
    xs: ArrayLike,
    flags: Sequence[bool],
    timeline: Sequence[ModeRun],
    unicycle: bool,
) -> tuple[list[float], list[Array], list[bool]]:
    """A log's samples (times, states, a flag each) with a sample added at each switch of the timeline
    that falls between two of them: the state there linear between its neighbours (as the monitor reads
    a trace; a unicycle's heading the short way round), flagged False. A sample's mode label holds
    from it to the next one, so labelled by :func:`mode_at` each mode's run in the log is the run the
    timeline says."""
    t = np.asarray(ts, dtype=float)
    x = np.asarray(xs, dtype=float)
    add_t: list[float] = []
    add_x: list[Array] = []
    for run in list(timeline)[1:]:
        b = run.start
        i = int(np.searchsorted(t, b))
        if not 0 < i < t.size or abs(t[i] - b) <= _TIE or abs(t[i - 1] - b) <= _TIE:
            continue
        frac = (b - t[i - 1]) / (t[i] - t[i - 1])
        d = x[i] - x[i - 1]
        if unicycle:
            d[2] = math.remainder(float(d[2]), math.tau)
        add_t.append(b)
        add_x.append(x[i - 1] + frac * d)
    all_t = [float(v) for v in t] + add_t
    all_x: list[Array] = list(x) + add_x
    all_f = [bool(v) for v in flags] + [False] * len(add_t)
    order = sorted(range(len(all_t)), key=lambda k: (all_t[k], k))
    return [all_t[k] for k in order], [all_x[k] for k in order], [all_f[k] for k in order]


def mode_at(timeline: Sequence[ModeRun], t: float) -> str:
    """The mode the timeline has at mission time ``t`` (a zero-length run labels nothing)."""
    name = timeline[0].name if timeline else ""
    for k, run in enumerate(timeline):
        if run.start <= t + _TIE and (run.end > run.start or k == len(timeline) - 1):
            name = run.name
    return name


def start_state(h: HybridAutomaton, world: World, x0: ArrayLike) -> Array:
    """The full state a run starts in from position (or state) ``x0``: a unicycle faces the first goal."""
    robot = kinematics(world.robot, world.dimension)
    return robot.initial(np.asarray(x0, dtype=float), initial_heading(h, world, x0))
