"""The state of N robots flying one hybrid automaton in one world: what every engine shares.

Responsibility: the per-start values of a run — time, state, mode, the parameters of the mode's
field set at its entry (u_γ's phase of eqs. 7–9, its centre, the x_d and δ of u_β, a circle task's
plane), the event times τᵢ, the mode timeline, the outcome and the samples — and the field of
eq. (31) evaluated from them: for many starts at once (numpy, or the compiled kernel of
:mod:`mitlnav.control.kernels`) and for one start as a :data:`~mitlnav.control.fields.Field` with
the fast single-state paths of :mod:`mitlnav.control.fields`. The rules of each mode kind (entry,
guards, exits) are in :mod:`mitlnav.control.modes`; the integrators (the reference's ``solve_ivp``,
the lockstep RK45 of the batch engine) and the sampled-data executor drive a fleet through them.
numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from mitlnav.control.fields import (
    Attract,
    CircleTask,
    ConvergeTask,
    Field,
    HoldTask,
    PhaseArrays,
    PhaseParameters,
    Repel,
    Sum,
    attract_batch,
    circle_batch,
    converge_batch,
    fixed_normal,
    phase_parameters,
    phase_parameters_batch,
    repel_pairs,
)
from mitlnav.control.flows import ModeRun, Outcome
from mitlnav.control.rk45 import dot
from mitlnav.control.robots import SPEED_HEADROOM, Unicycle, kinematics
from mitlnav.plan.automaton import HybridAutomaton
from mitlnav.plan.bounds import At
from mitlnav.plan.guidance import Approach
from mitlnav.trajectory import Trajectory
from mitlnav.world.inflate import inflated
from mitlnav.world.model import CIRCLE_RADIAL_GAIN, Ball, Phase, World

__all__ = [
    "Fleet",
    "FieldTables",
    "StartRecord",
    "Status",
    "LegRun",
    "TASK_NONE",
    "TASK_CIRCLE",
    "TASK_CONVERGE",
]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: The task law of a task mode, as the field tables code it.
TASK_NONE, TASK_CIRCLE, TASK_CONVERGE = 0, 1, 2

#: How often (s) a routed reach checks its way where the robot can be pushed off it (docs/guidance.md).
CHECK_PERIOD = 0.5

#: u_β's widened band around the rays Mᵢ (docs/numerics.md §5) and the angular tolerance of Mᵢ itself.
BAND_ANGLE, RAY_TOL = 0.2, 1e-9


class Status:
    """Where a start is in its mode: ``ENTER`` (the mode's entry rules are due), ``RUN`` (integrating
    or flying its field), ``OVER`` (the run ended)."""

    ENTER, RUN, OVER, RESTART = 0, 1, 2, 3


@dataclass(frozen=True, slots=True)
class LegRun:
    """One leg a guided reach flew (docs/guidance.md): its label (``reach:A@2``), via-point, arrival
    radius, deadline (absolute), and why the reach was routed."""

    name: str
    via: tuple[float, ...]
    radius: float
    deadline: float
    reason: str = ""


class FieldTables(NamedTuple):
    """What the compiled kernel reads to evaluate the field of eq. (31) for start i in mode q.

    Per mode (indexed by q): ``has_att`` (u_γ present), ``task_code`` (TASK_NONE, TASK_CIRCLE,
    TASK_CONVERGE), ``task_c`` (the task's centre), ``speed`` / ``sign`` (a circle's speed and sense,
    +1 clockwise), ``conv_gain`` (a converge task's k_b), ``avoid`` (which sets u_β acts for).
    Per start (indexed by i): ``att_c`` (u_γ's centre x_d), ``rho0``, ``rho_inf``, ``lam``, ``t0`` (its
    phase, eqs. 6–9, and the phase's start), ``k_v_t1`` (the gain k and the speed-limited funnel's v
    and t1), ``circ_r``, ``u1``, ``u2`` (a circle task's radius and plane), ``goal`` (u_β's x_d),
    ``shell`` (δᵢ = δ(δ + 2rᵢ) per set), ``normal`` (the fixed unit normals nᵢ of n > 2).
    Per set: ``all_c``, ``field_r`` (centres and radii grown by the body and the margin). And u_β's
    options: ``band``, ``band_angle``, ``ray_tol``.
    """

    has_att: NDArray[np.bool_]
    att_c: Array
    rho0: Array
    rho_inf: Array
    lam: Array
    t0: Array
    k_v_t1: Array
    task_code: IntArray
    task_c: Array
    speed: Array
    sign: Array
    conv_gain: Array
    circ_r: Array
    u1: Array
    u2: Array
    avoid: NDArray[np.bool_]
    shell: Array
    normal: Array
    goal: Array
    all_c: Array
    field_r: Array
    band: bool
    band_angle: float
    ray_tol: float


@dataclass(frozen=True)
class StartRecord:
    """One start's run as every engine reports it (without an engine's own work counters).

    ``cause`` is a short key for grouping failures: ``""`` (done), ``"deadline"``, ``"collision"``,
    ``"workspace"``, ``"funnel"``, ``"stalled"``, ``"budget"`` or ``"integrator"``. ``obstacle_minima``
    maps every obstacle O to the least ‖x − c_O‖ − r_O over the samples; ``min_clearance`` is the least
    of them minus the body radius (the body's surface) and ``nearest_obstacle`` where it is attained.
    """

    trajectory: Trajectory
    modes: tuple[ModeRun, ...]
    events: dict[str, float]
    outcome: Outcome
    reason: str
    cause: str
    min_clearance: float
    nearest_obstacle: str | None
    peak_speed: float
    obstacle_minima: Mapping[str, float]
    notes: tuple[str, ...]
    legs: tuple[LegRun, ...] = ()


class Fleet:
    """N starts of one automaton in one world (see the module docstring).

    ``states`` has shape (N, m): the robot's full states (m = n for the single integrator, (x, y, θ)
    for the unicycle). ``t_final`` is the end of the trace; a terminal mode holds position until then.
    ``check_period`` (s): how often a routed reach checks that the robot is still on its way
    (:class:`~mitlnav.control.modes.Reach`); infinite for a robot nothing pushes off it.
    """

    def __init__(
        self,
        h: HybridAutomaton,
        world: World,
        states: Array,
        t_final: float,
        *,
        check_period: float = math.inf,
    ) -> None:
        self.h, self.world, self.t_final = h, world, float(t_final)
        self.robot = kinematics(world.robot, world.dimension)
        self.unicycle = isinstance(self.robot, Unicycle)
        self.limit = None if world.robot.max_speed is None else SPEED_HEADROOM * world.robot.max_speed
        N, size = states.shape
        n = world.dimension
        self.N, self.size, self.dim = N, size, n
        self.names = list(h.Q)
        self.index = {q: i for i, q in enumerate(self.names)}
        # sample labels: the modes' names, and the legs of guided reaches added as they are flown
        self.labels: list[str] = list(self.names)
        self._label_at = dict(self.index)
        all_names = tuple(world.regions) + tuple(world.obstacles)
        self.all_names = all_names
        self.set_index = {s: j for j, s in enumerate(all_names)}
        self.all_c = np.array([world.ball(s).center for s in all_names], dtype=float).reshape(-1, n)
        self.all_r = np.array([world.ball(s).radius for s in all_names], dtype=float)
        self.grown = inflated(world)
        self.field_r = np.array([self.grown.ball(s).radius for s in all_names], dtype=float)
        nq, ns = len(self.names), len(all_names)
        # per mode: the terms of its field (filled in by the mode rules)
        self.has_att = np.zeros(nq, dtype=bool)
        self.task_code = np.zeros(nq, dtype=np.int64)
        self.task_c = np.zeros((nq, n))
        self.speed, self.sign, self.conv_gain = np.zeros(nq), np.ones(nq), np.zeros(nq)
        self.avoid = np.zeros((nq, ns), dtype=bool)
        self.band = world.controller.band
        # per start: the field's parameters, set at each (sub)phase's entry
        self.att_c = np.zeros((N, n))
        self.goal = np.zeros((N, n))
        self.delta = np.zeros(N)
        self.shell = np.ones((N, ns))
        self.normal = np.zeros((N, ns, n))
        self.rho0, self.rho_inf, self.lam, self.t0 = np.ones(N), np.zeros(N), np.zeros(N), np.zeros(N)
        self.k_v_t1 = np.zeros((N, 3))  # u_γ's k and the speed-limited funnel's v, t1 (PhaseParameters)
        self.k_v_t1[:, 0] = float(world.controller.k)
        self.circ_r, self.u1, self.u2 = np.zeros(N), np.zeros((N, n)), np.zeros((N, n))
        # per start: where it is
        self.t = np.zeros(N)
        self.y = np.array(states, dtype=float)
        self.q = np.full(N, self.index[h.initial], dtype=np.int64)
        self.label = self.q.copy()
        self.status = np.full(N, Status.ENTER, dtype=np.int64)
        self.t_bound = np.zeros(N)
        self.mode_t0 = np.zeros(N)
        self.release = np.full(N, -np.inf)
        self.ev_times: dict[str, Array] = {
            e: np.full(N, np.nan) for e in h.E if e not in ("elapsed", "violation")
        }
        self.evals = np.zeros(N, dtype=np.int64)  # the engines' work, for the task budget
        #: bumped whenever a start's field changes (a phase, a goal of u_β, a mode, a circle's plane):
        #: a one-state field built from the tables stays valid while its epoch does
        self.epoch = np.zeros(N, dtype=np.int64)
        # a reach's guard ball (its region's, or a leg's via-point), and a guided reach's route
        self.guard_c = np.zeros((N, n))
        self.guard_r = np.zeros(N)
        self.leg = np.zeros(N, dtype=np.int64)  # the leg being flown (1, 2, …), 0 on the final approach
        self.routes: list[tuple[Approach, list[float]] | None] = [None] * N  # the route, legs' deadlines
        self.seg_a, self.seg_b = np.zeros((N, n)), np.zeros((N, n))  # the stretch the robot flies now
        #: re-check a reach's route every ``check_period`` s (docs/guidance.md) — set by engines whose
        #: robot can be pushed off it (a disturbance, a sampled loop's noise); inf: never
        self.check_period = float(check_period)
        self.check_at = np.full(N, np.inf)
        self.legs_flown: list[list[LegRun]] = [[] for _ in range(N)]
        #: seconds taken off every deadline u_γ aims at: a sampled loop's detection delay (else 0)
        self.deadline_budget = 0.0
        # results
        self.outcome: list[Outcome] = ["done"] * N
        self.reason = ["every task completed"] * N
        self.cause = [""] * N
        self.timeline: list[list[ModeRun]] = [[] for _ in range(N)]
        self.notes: list[list[str]] = [[] for _ in range(N)]
        # samples: flat chunks (start, t, state, label) appended in time order per start
        self.s_idx: list[IntArray] = []
        self.s_t: list[Array] = []
        self.s_x: list[Array] = []
        self.s_lab: list[IntArray] = []
        self.cut: dict[int, tuple[float, float]] = {}  # samples of a stall's replay to drop
        radii = [b.ball.radius for b in world.regions.values()] + [
            o.ball.radius for o in world.obstacles.values()
        ]
        self.ds = max(1e-3, min(radii) / 25.0) if radii else 0.05
        self.dt_max = min(world.simulation.max_step, 0.05)

    # -- the robot's points ---------------------------------------------------------------------
    def point(self, y: Array) -> Array:
        """The controlled points of states ``y`` (k, m): what the field, the guards and the funnel see."""
        return y if not self.unicycle else self.robot.point(y)

    def centre(self, y: Array) -> Array:
        """The body centres of states ``y`` (k, m): what collisions, the workspace and the checker see."""
        return y if not self.unicycle else self.robot.centre(y)

    def view(self, on: str, y: Array) -> Array:
        return self.point(y) if on == "point" else self.centre(y)

    # -- bookkeeping ----------------------------------------------------------------------------
    def label_of(self, name: str) -> int:
        """The sample label number of ``name`` (a mode, or a leg ``reach:A@2`` added on first use)."""
        at = self._label_at.get(name)
        if at is None:
            at = self._label_at[name] = len(self.labels)
            self.labels.append(name)
        return at

    def resolve(self, at: At, idx: IntArray) -> Array:
        """A bound ``τ + offset`` (or a number) for the starts ``idx``, with their realised τ's."""
        if at.event is None:
            return np.full(idx.shape, at.offset)
        return at.offset + self.ev_times[at.event][idx]

    def events_of(self, i: int) -> dict[str, float]:
        return {e: float(v[i]) for e, v in self.ev_times.items() if not math.isnan(v[i])}

    def set_event(self, event: str | None, idx: IntArray, t: Array) -> None:
        if event:
            self.ev_times[event][idx] = t

    def stay(self, i: int, name: str, event: str | None, exit_: str, zero: bool = False) -> None:
        """Record start i's stay in ``name`` (from the mode's entry, or of zero length) and why it left."""
        t = float(self.t[i])
        self.timeline[i].append(ModeRun(name, t if zero else float(self.mode_t0[i]), t, event, exit_))

    def fail(self, i: int, outcome: Outcome, reason: str, cause: str) -> None:
        self.outcome[i], self.reason[i], self.cause[i] = outcome, reason, cause

    def goto(self, idx: IntArray, target: str) -> None:
        """The starts ``idx`` switch to mode ``target``: its entry rules are due."""
        self.q[idx] = self.index[target]
        self.label[idx] = self.q[idx]
        self.epoch[idx] += 1
        self.status[idx] = Status.ENTER
        self.leg[idx] = 0
        self.check_at[idx] = np.inf
        for i in np.atleast_1d(idx).tolist():
            self.routes[i] = None

    def nearest(self, x: Array, k: int = 3) -> str:
        """The ``k`` sets nearest to the point ``x``, with their clearances (for reasons)."""
        cl = np.linalg.norm(x[None, :] - self.all_c, axis=-1) - self.all_r
        order = np.argsort(cl)[:k]
        names = self.all_names
        return ", ".join(
            f"{names[i]} ({'inside, ' if cl[i] <= 0 else ''}{cl[i]:.3g} from its surface)" for i in order
        )

    def sample(self, idx: IntArray, t: Array, x: Array, label: IntArray) -> None:
        self.s_idx.append(idx)
        self.s_t.append(t)
        self.s_x.append(x)
        self.s_lab.append(label)

    # -- the field's parameters ------------------------------------------------------------------
    def phase(self, idx: IntArray) -> PhaseArrays:
        k, v, t1 = self.k_v_t1[idx, 0], self.k_v_t1[idx, 1], self.k_v_t1[idx, 2]
        return PhaseArrays(self.rho0[idx], self.rho_inf[idx], self.lam[idx], k, v, t1)

    def xi(self, idx: IntArray, t: Array, x: Array) -> Array:
        """u_γ's ξ = ‖x − x_d‖²/ρ(t − t0) (eq. 10) for the starts ``idx`` at points ``x``, with their phases
        (:func:`~mitlnav.control.fields.attract_xi_batch`'s arithmetic, without building the arrays
        of every phase parameter when no start has the speed-limited funnel)."""
        if idx.size == 1:
            return np.array([self.xi1(int(idx[0]), float(t[0]), x[0].tolist())])
        e = x - self.att_c[idx]
        t1 = self.k_v_t1[idx, 2]
        if np.any(t1 > 0.0):
            rho = self.phase(idx).rho_half_alpha(t - self.t0[idx])[0]
        else:
            rho0, rho_inf = self.rho0[idx], self.rho_inf[idx]
            rho = (rho0 - rho_inf) * np.exp(-self.lam[idx] * (t - self.t0[idx])) + rho_inf
        out: Array = dot(e, e) / rho
        return out

    def xi1(self, i: int, t: float, p: list[float]) -> float:
        """:meth:`xi` for one start at one point (a list of floats): the same float."""
        if self.k_v_t1[i, 2] > 0.0:  # the speed-limited funnel: its array arithmetic
            ii = np.array([i])
            rho = self.phase(ii).rho_half_alpha(np.array([t]) - self.t0[ii])[0]
            e = np.array([p]) - self.att_c[ii]
            return float((dot(e, e) / rho)[0])
        acc = 0.0
        for k, (v, c) in enumerate(zip(p, self.att_c[i].tolist(), strict=True)):
            acc = (v - c) * (v - c) if k == 0 else acc + (v - c) * (v - c)
        rho0, rho_inf = float(self.rho0[i]), float(self.rho_inf[i])
        decay = float(np.exp(-self.lam[i] * (t - self.t0[i])))
        return acc / ((rho0 - rho_inf) * decay + rho_inf)

    def phase_of(self, i: int) -> PhaseParameters:
        """Start i's phase as :class:`~mitlnav.control.fields.PhaseParameters` (for its one-state field)."""
        k, v, t1 = (float(a) for a in self.k_v_t1[i])
        c = tuple(float(a) for a in self.att_c[i])
        return PhaseParameters(
            float(self.rho0[i]), float(self.rho_inf[i]), float(self.lam[i]), k, c, None, (), v, t1
        )

    def set_phase(
        self, idx: IntArray, x: Array, ball: Ball, time_left: Array, margin: float, override: Phase | None
    ) -> None:
        """u_γ's phase (eqs. 7–9) toward ``ball`` for the starts ``idx`` at points ``x``, from now.

        The batch formulas (:func:`~mitlnav.control.fields.phase_parameters_batch`, element by
        element), or under a speed limit or an override :func:`~mitlnav.control.fields.phase_parameters`
        start by start (a leg too fast for eq. 6 gets the speed-limited funnel, ``v`` and ``t1``; an
        override is checked against eqs. 7–9 and its violations become the start's notes).
        """
        c = self.world.controller
        self.att_c[idx] = np.asarray(ball.center, dtype=float)
        if self.limit is None and override is None:
            p = phase_parameters_batch(x, ball, time_left, k=c.k, margin=margin)
            self.rho0[idx], self.rho_inf[idx], self.lam[idx] = p.rho0, p.rho_inf, p.l
            self.k_v_t1[idx] = (c.k, 0.0, 0.0)
        else:
            for j, i in enumerate(idx.tolist()):
                q = phase_parameters(
                    x[j],
                    ball,
                    float(time_left[j]),
                    k=c.k,
                    margin=margin,
                    override=override,
                    max_speed=None if override is not None else self.limit,
                )
                self.rho0[i], self.rho_inf[i], self.lam[i] = q.rho0, q.rho_inf, q.l
                self.k_v_t1[i] = (q.k, q.v, q.t1)
                self.notes[i].extend(f"mode {self.labels[self.label[i]]}: {w}" for w in q.warnings)
        self.t0[idx] = self.t[idx]
        self.epoch[idx] += 1

    def set_repel(self, idx: IntArray, goal: Array, delta: float) -> None:
        """u_β's x_d (``goal``, shape (n,)) and shell width δ (eq. 29) for the starts ``idx``."""
        self.goal[idx] = goal
        self.delta[idx] = delta
        self.epoch[idx] += 1
        self.shell[idx] = delta * (delta + 2.0 * self.field_r)
        if self.dim > 2 and self.all_r.size:
            normals = np.array([fixed_normal(c - goal) for c in self.all_c])
            self.normal[idx] = normals

    # -- the field of eq. (31) -------------------------------------------------------------------
    def tables(self) -> FieldTables:
        """The field's tables for the compiled kernel."""
        return FieldTables(
            self.has_att,
            self.att_c,
            self.rho0,
            self.rho_inf,
            self.lam,
            self.t0,
            self.k_v_t1,
            self.task_code,
            self.task_c,
            self.speed,
            self.sign,
            self.conv_gain,
            self.circ_r,
            self.u1,
            self.u2,
            self.avoid,
            self.shell,
            self.normal,
            self.goal,
            self.all_c,
            self.field_r,  # u_β sees the sets grown by the body and the margin
            bool(self.band),
            BAND_ANGLE,
            RAY_TOL,
        )

    def field_numpy(self, idx: IntArray, t: Array, x: Array) -> Array:
        """Σ of the modes' terms at (t, x) for the starts ``idx``, each term over all its starts at once."""
        qs = self.q[idx]
        out = np.zeros_like(x)
        att = np.flatnonzero(self.has_att[qs])
        if att.size:
            ia = idx[att]
            out[att] = attract_batch(self.att_c[ia], self.phase(ia), self.t0[ia], t[att], x[att])
        code = self.task_code[qs]
        circ = np.flatnonzero(code == TASK_CIRCLE)
        if circ.size:
            ic, qc = idx[circ], qs[circ]
            out[circ] = circle_batch(
                self.task_c[qc],
                self.speed[qc],
                self.sign[qc],
                self.circ_r[ic],
                self.u1[ic],
                self.u2[ic],
                x[circ],
                CIRCLE_RADIAL_GAIN,
            )
        conv = np.flatnonzero(code == TASK_CONVERGE)
        if conv.size:
            qv = qs[conv]
            out[conv] += converge_batch(self.task_c[qv], self.conv_gain[qv], x[conv])
        if self.all_r.size:
            q = x[:, None, :] - self.all_c
            d = dot(q, q) - self.field_r**2
            rows, cols = np.nonzero((d < self.shell[idx]) & self.avoid[qs])
            if rows.size:
                ir = idx[rows]
                terms = repel_pairs(
                    x[rows],
                    self.goal[ir],
                    self.all_c[cols],
                    self.field_r[cols],
                    self.shell[ir, cols],
                    self.normal[ir, cols],
                    band=self.band,
                    band_angle=BAND_ANGLE,
                    ray_tol=RAY_TOL,
                )
                for j in range(self.dim):
                    out[:, j] += np.bincount(rows, weights=terms[:, j], minlength=x.shape[0])
        return out

    def field_of(self, i: int) -> Field:
        """Start i's field of eq. (31) in its current mode as one callable ``f(t, x)`` with the fast
        single-state paths of :mod:`~mitlnav.control.fields` (the same arithmetic as
        :meth:`field_numpy`, whose rows it equals to rounding)."""
        qi = int(self.q[i])
        parts: list[Field] = []
        if self.has_att[qi]:
            parts.append(Attract(self.att_c[i].copy(), self.phase_of(i), float(self.t0[i])))
        code = int(self.task_code[qi])
        if code == TASK_CIRCLE:
            parts.append(
                CircleTask(
                    self.task_c[qi].copy(),
                    float(self.circ_r[i]),
                    self.u1[i].copy(),
                    self.u2[i].copy(),
                    float(self.speed[qi]),
                    bool(self.sign[qi] > 0),
                    CIRCLE_RADIAL_GAIN,
                )
            )
        elif code == TASK_CONVERGE:
            parts.append(ConvergeTask(self.task_c[qi].copy(), float(self.conv_gain[qi])))
        cols = np.flatnonzero(self.avoid[qi])
        if cols.size:
            balls = [Ball(tuple(self.all_c[j].tolist()), float(self.field_r[j])) for j in cols.tolist()]
            names = tuple(self.all_names[j] for j in cols.tolist())
            parts.append(
                Repel.around(self.goal[i].copy(), balls, float(self.delta[i]), band=self.band, names=names)
            )
        if not parts:
            return HoldTask()
        return Sum(*parts)

    # -- results ----------------------------------------------------------------------------------
    def records(self) -> list[StartRecord]:
        """Every start's trajectory and statistics, assembled from the flat samples of the whole fleet.

        The per-sample work (the clearance to every obstacle, the speeds) is done over all the starts'
        samples at once and reduced per start; a row's floats are the same as for the start alone.
        """
        idx = np.concatenate(self.s_idx)
        order = np.argsort(idx, kind="stable")
        idx = idx[order]
        t = np.concatenate(self.s_t)[order]
        x = np.concatenate(self.s_x)[order]
        lab = np.concatenate(self.s_lab)[order]
        # within a run of equal times the last sample wins (the next mode's first sample)
        keep = np.ones(t.size, dtype=bool)
        keep[:-1] = (t[1:] > t[:-1]) | (idx[1:] != idx[:-1])
        if self.cut:  # a stall's replayed samples are dropped (the reference's replay, docs/numerics.md §3)
            at = np.searchsorted(idx, np.arange(self.N + 1))
            for i, (lo, hi) in self.cut.items():
                ti = t[at[i] : at[i + 1]]
                keep[at[i] : at[i + 1]] &= ~((ti > lo) & (ti < hi))
        idx, t, states, lab = idx[keep], t[keep], x[keep], lab[keep]
        if not np.all(np.isfinite(states)):
            bad = int(np.argmax(~np.all(np.isfinite(states), axis=1)))
            from mitlnav.errors import SimulationError

            raise SimulationError(f"non-finite state at t = {t[bad]:.6g}: the integrator diverged")
        x, heading = self.centre(states), self.robot.heading(states)
        bounds = np.searchsorted(idx, np.arange(self.N + 1))
        first, count = bounds[:-1], np.diff(bounds)
        minima, min_cl, nearest = self._clearances(x, first, count)
        peak = self._peak_speeds(idx, t, x, first, count)
        labels = np.array(self.labels, dtype=object)[lab].tolist()
        obstacles = tuple(self.world.obstacles)
        out: list[StartRecord] = []
        for i in range(self.N):
            a, b = int(bounds[i]), int(bounds[i + 1])
            events = self.events_of(i)
            out.append(
                StartRecord(
                    Trajectory(
                        t[a:b], x[a:b], tuple(labels[a:b]), events, None if heading is None else heading[a:b]
                    ),
                    tuple(self.timeline[i]),
                    events,
                    self.outcome[i],
                    self.reason[i],
                    self.cause[i],
                    min_cl[i],
                    nearest[i],
                    peak[i],
                    dict(zip(obstacles, minima[i], strict=True)),
                    tuple(self.notes[i]),
                    tuple(self.legs_flown[i]),
                )
            )
        return out

    def _clearances(
        self, x: Array, first: IntArray, count: IntArray
    ) -> tuple[list[list[float]], list[float], list[str | None]]:
        """Per start: the least ‖x − c‖ − r over its samples for every obstacle, the minimum clearance of
        the body's surface (the least of them minus the body radius) and the obstacle where it is attained
        (the first sample, then the first obstacle, on a tie)."""
        obstacles = tuple(self.world.obstacles)
        if not obstacles:
            return [[] for _ in range(self.N)], [math.inf] * self.N, [None] * self.N
        rr = self.world.robot.radius
        per = np.empty((self.N, len(obstacles)))
        for j, o in enumerate(obstacles):
            ball = self.world.ball(o)
            q = x - np.asarray(ball.center, dtype=float)
            d = np.sqrt(dot(q, q)) - ball.radius
            per[:, j] = np.minimum.reduceat(d, first)  # every start has a sample (its start)
        cl = per - rr
        best = np.min(cl, axis=1)
        j_best = np.argmin(cl, axis=1)
        ties = np.flatnonzero(np.sum(cl == best[:, None], axis=1) > 1)
        if ties.size:  # rare: resolved as one argmin over (sample, obstacle), sample-major
            centres = np.array([self.world.ball(o).center for o in obstacles], dtype=float)
            radii = np.array([self.world.ball(o).radius for o in obstacles], dtype=float)
            for i in ties.tolist():
                q = x[int(first[i]) : int(first[i] + count[i]), None, :] - centres
                j_best[i] = int(np.argmin(np.sqrt(dot(q, q)) - radii - rr)) % len(obstacles)
        return per.tolist(), best.tolist(), [obstacles[j] for j in j_best.tolist()]

    def _peak_speeds(
        self, idx: IntArray, t: Array, x: Array, first: IntArray, count: IntArray
    ) -> list[float]:
        """Per start: the largest speed between consecutive samples (0 for a single sample)."""
        peak = np.zeros(self.N)
        own = count > 1
        if own.any():
            dt = np.diff(t)
            speed = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
            speed[idx[1:] != idx[:-1]] = -np.inf  # the pair from one start's last sample to the next's first
            peak[own] = np.maximum.reduceat(speed, first[own])
        return peak.tolist()
