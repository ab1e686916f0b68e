"""The public Python API: orchestration of the pipeline stages, nothing else.

``read_spec`` / ``parse_spec`` (text → :class:`Spec`), ``plan`` (Spec [+ World] → :class:`Plan`:
normalise, decompose, schedule, build), ``run`` (Plan + World → :class:`~mitlnav.control.simulate.Run`)
and ``check`` (Spec + Trajectory + World → :class:`~mitlnav.check.verdict.Verdict`, on the *original*
formula). Errors that point into a spec get the spec's text attached here, so that every
diagnostic can show the line and a caret.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mitlnav.errors import MitlError, SimulationError, Source, SpecError, TrajectoryError
from mitlnav.files import SPEC_LIMIT, read_text
from mitlnav.mitl.parser import parse
from mitlnav.mitl.passes import conjuncts, horizon, normalize
from mitlnav.mitl.printer import to_text
from mitlnav.mitl.syntax import Formula
from mitlnav.plan.automaton import HybridAutomaton, build
from mitlnav.plan.decompose import Decomposition, decompose
from mitlnav.plan.disjunction import branches, estimated_cost
from mitlnav.plan.order import OrderSearch, branch_and_bound
from mitlnav.plan.result import Branch, Plan, Spec
from mitlnav.plan.schedule import Schedule, schedule
from mitlnav.world.model import MAX_LENGTH, World

if TYPE_CHECKING:  # numpy, scipy (simulate) and the monitor load only when a run or a check is asked for
    import numpy as np
    from numpy.typing import ArrayLike, NDArray

    from mitlnav.check.atoms import Interpolation
    from mitlnav.check.verdict import Verdict
    from mitlnav.control.executor import Command, Executor
    from mitlnav.control.run import Run
    from mitlnav.plan.guidance import Approach
    from mitlnav.sweep import SweepTable
    from mitlnav.trajectory import Trajectory

__all__ = [
    "Spec",
    "Plan",
    "read_spec",
    "parse_spec",
    "spec_of_world",
    "load_world",
    "plan",
    "run",
    "check",
    "trajectory_of",
    "simulation_horizon",
    "sweep",
    "accepted",
    "Executor",
    "Command",
]


def parse_spec(text: str, name: str = "<string>") -> Spec:
    """Parse spec text; errors name ``name`` with line, column and caret."""
    source = Source(text, name)
    try:
        return Spec(parse(text, name), source)
    except SpecError as e:
        raise e.with_source(source) if e.source is None else e from None


def read_spec(path: str | Path) -> Spec:
    """Read and parse a ``.mitl`` file."""
    p = Path(path)
    return parse_spec(read_text(p, SPEC_LIMIT, what="spec file"), str(p))


def load_world(path: str | Path) -> World:
    """Read and validate a world file (YAML; loaded only by the commands that take a world)."""
    from mitlnav.world.loader import load_world as _load_world

    return _load_world(path)


def spec_of_world(world: World) -> Spec:
    """The spec a world file names (``spec:`` or ``formula:``)."""
    return parse_spec(world.formula_text, world.spec_name)


def _kinds(world: World) -> dict[str, str]:
    kinds = {name: "region" for name in world.regions}
    kinds.update({name: "obstacle" for name in world.obstacles})
    return kinds


def plan(
    spec: Spec,
    world: World | None = None,
    *,
    guide: bool = True,
    hold_window: str | None = None,
    order: OrderSearch = branch_and_bound,
) -> Plan:
    """Normalise, decompose (eqs. 33, 35), schedule and build the hybrid automaton (Def. 4).

    With a world, names are checked against it, its obstacles are avoided in every mode, travel
    times are bounded at its speed limit, the preflight warnings (Prop. 5 separation per mode,
    δ against r̄) are collected, and reach modes whose straight approach would be trapped are
    guided through via-points (:func:`mitlnav.plan.guidance.refine`; a trapped mode with no free
    route is refused). ``guide=False`` keeps the paper's automaton as built (for comparisons).
    ``hold_window`` (``"exact"`` or ``"paper"``) overrides the world's ``planner.hold_window``
    (default ``"exact"``); ``order`` is the visiting-order search the scheduler uses
    (:mod:`mitlnav.plan.order`; default branch and bound, EDD as the first incumbent).
    """
    try:
        normal = normalize(spec.formula)
        if hold_window is None:
            hold_window = world.planner.hold_window if world else "exact"
        alternatives = branches(normal)
    except SpecError as e:
        raise (e.with_source(spec.source) if e.source is None else e) from None
    tried: list[tuple[Formula, float, _Planned]] = []
    failed: list[tuple[Formula, MitlError]] = []
    for alt in alternatives:
        try:
            result = _plan_branch(alt, world, guide=guide, hold_window=hold_window, order=order)
        except MitlError as e:
            if len(alternatives) == 1:
                raise (
                    e.with_source(spec.source) if isinstance(e, SpecError) and e.source is None else e
                ) from None
            failed.append((alt, e))
            continue
        tried.append((alt, estimated_cost(result[1], world), result))
    if not tried:  # every alternative failed: the first one's error, the others' reasons in the hint
        err = failed[0][1]
        others = "; ".join(f"{to_text(f)}: {_reason(e)}" for f, e in failed[1:])
        if not isinstance(err, SpecError):
            raise err
        hint = f"none of the {len(failed)} alternatives (bounded DNF) can be planned; the others: {others}"
        raise type(err)(err.reason, source=spec.source, span=err.span, hint=hint) from None
    best = min(range(len(tried)), key=lambda i: tried[i][1])
    alt, cost, (d, s, h, warnings, guided, example) = tried[best]
    report: list[Branch] = []
    if len(alternatives) > 1:
        for i, (f, c, _) in enumerate(tried):
            why = (
                "chosen: least estimated travel"
                if i == best
                else f"estimated travel {c:.3g} s ≥ {cost:.3g} s"
            )
            report.append(Branch(to_text(f), c, i == best, why))
        for f, err in failed:
            report.append(Branch(to_text(f), None, False, _reason(err)))
    return Plan(
        spec, alt if len(alternatives) > 1 else normal, d, s, h, warnings, guided, tuple(report), example
    )


_Planned = tuple[
    Decomposition, Schedule, HybridAutomaton, tuple[str, ...], "tuple[Approach, ...]", HybridAutomaton | None
]


def _reason(e: MitlError) -> str:
    return e.reason if isinstance(e, SpecError) else str(e)


def _plan_branch(
    phi: Formula, world: World | None, *, guide: bool, hold_window: str, order: OrderSearch
) -> _Planned:
    """Decompose, schedule, build (and guide) one conjunction."""
    tasked = frozenset(n for n, r in world.regions.items() if r.task is not None) if world else frozenset()
    d = decompose(phi, _kinds(world) if world else None, hold_window=hold_window, tasked=tasked)
    s = schedule(d, world=world, order=order)
    h = build(
        s,
        obstacles=tuple(world.obstacles) if world else (),
        dimension=world.dimension if world else None,
        start=world.start if world else None,
        world=world,
    )
    warnings: tuple[str, ...] = s.warnings
    guided: tuple[Approach, ...] = ()
    example: HybridAutomaton | None = None
    if world is not None:
        from mitlnav.plan.guidance import refine, route_at_run_time
        from mitlnav.plan.preflight import preflight  # numpy: only when a world is given

        warnings += preflight(h, world)
        if guide:
            h = route_at_run_time(h, world)
            legs, guided = refine(h, world)
            if guided:
                from mitlnav.plan.feasibility import refuse_funnel_speed

                # flown from the world's start, the reach is guided: its funnels into small via-point
                # balls end later than the direct reach the preflight walked
                refuse_funnel_speed(legs, world)
                example = legs
        if world.robot.sampled:
            from mitlnav.plan.feasibility import refuse_slow_loop

            refuse_slow_loop(example or h, world)  # the rate each leg needs (docs/robot.md)
    return d, s, h, warnings, guided, example


def simulation_horizon(p: Plan) -> float:
    """How long to simulate: the formula's horizon (docs/semantics.md §5), or the plan's end when that is later.

    Unbounded parts (``G ¬O``) have an infinite horizon; they are then checked on [0, T] with T the
    largest finite horizon of the conjuncts, or the plan's latest end.
    """
    finite = [horizon(c) for c in conjuncts(p.normalized)]
    finite = [h for h in finite if math.isfinite(h)]
    plan_end = 0.0
    for v in p.schedule.visits:
        end = p.schedule.end_of(v)
        late = p.schedule.latest(end)
        plan_end = max(plan_end, late if math.isfinite(late) else p.schedule.timing[v.id].latest)
    t = max([*finite, plan_end, 0.0])
    return t if t > 0 else 1.0


def run(
    p: Plan, world: World, *, t_final: float | None = None, noise_seed: int = 0, engine: str = "auto"
) -> Run:
    """Simulate the plan's automaton in ``world`` to ``t_final`` (default: :func:`simulation_horizon`).

    A world whose robot has a ``control_rate`` is flown in its sampled control loop, through the
    executor (:func:`mitlnav.control.sampled.simulate_sampled`; ``noise_seed`` seeds its pose errors);
    any other world in continuous time: by the lockstep RK45 of the batch engine on numpy
    (``engine="auto"``, :func:`mitlnav.control.batch.simulate_batch` with one start: scipy's RK45 written
    out, the same runs to 1e-6 s, numpy only), or by the ``solve_ivp`` reference
    (``engine="reference"``, :func:`mitlnav.control.simulate.simulate`; it also notes where the speed
    limit saturated the field, and has a wall-clock safety net).
    Floating-point trouble (a world whose numbers overflow the fields, eqs. 15 and 29–32) is a
    :class:`~mitlnav.errors.SimulationError` that says so, never a numpy warning or a traceback: numpy's
    warnings are off during the run (a non-finite state is caught by the simulator itself).
    """
    import numpy as np

    horizon_ = t_final if t_final is not None else simulation_horizon(p)
    try:
        with np.errstate(all="ignore"):
            if world.robot.sampled:
                from mitlnav.control.sampled import simulate_sampled

                return simulate_sampled(p.automaton, world, t_final=horizon_, noise_seed=noise_seed)
            if engine == "reference":
                from mitlnav.control.simulate import simulate

                return simulate(p.automaton, world, t_final=horizon_)
            if engine != "auto":
                raise MitlError(f"engine must be auto or reference, got {engine!r}")
            return _lockstep(p, world, horizon_)
    except ArithmeticError as e:  # OverflowError, ZeroDivisionError, FloatingPointError
        raise SimulationError(
            f"floating-point failure during the run ({type(e).__name__}: {e}); the world's numbers "
            "(coordinates, radii, gains, speeds) are too large or too small for the vector fields"
        ) from None


def _lockstep(p: Plan, world: World, t_final: float) -> Run:
    """One start in continuous time on the batch engine's numpy RK45 (no scipy, no numba), as a Run."""
    import time

    import numpy as np

    from mitlnav.control.batch import simulate_batch
    from mitlnav.control.run import Run as _Run

    started = time.perf_counter()
    (b,) = simulate_batch(
        p.automaton, world, np.asarray([world.start], dtype=float), t_final=t_final, engine="numpy"
    )
    return _Run(
        b.trajectory,
        b.modes,
        b.events,
        b.outcome,
        b.reason,
        b.min_clearance,
        b.nearest_obstacle,
        b.peak_speed,
        b.rhs_evaluations,
        time.perf_counter() - started,
        (*b.notes, *_saturated(b.trajectory, b.modes, world)),
        world.margin,
        world.robot.max_speed,
        b.legs,
    )


def _saturated(traj: Trajectory, modes: Sequence[Any], world: World) -> tuple[str, ...]:
    """Where a single integrator flew at its speed limit (its field asked for more and was saturated,
    robots.py's law): a note per mode, as the reference engine gives."""
    import numpy as np

    from mitlnav.control.robots import SPEED_HEADROOM

    limit = world.robot.max_speed
    if limit is None or world.robot.is_unicycle or len(traj.t) < 2:
        return ()
    cap = SPEED_HEADROOM * limit
    dt = np.diff(traj.t)
    speed = np.linalg.norm(np.diff(traj.x, axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
    at_cap = speed >= cap * (1.0 - 1e-3)  # a chord of the dense output, a hair under the arc's speed
    notes = []
    for m in modes:
        inside = (traj.t[:-1] >= m.start) & (traj.t[1:] <= m.end) & at_cap
        busy = float(np.sum(dt[inside]))
        if busy > 0.0:
            notes.append(
                f"mode {m.name}: flown at the speed limit ({SPEED_HEADROOM:g}·max_speed = {cap:.4g}) for "
                f"{busy:.3g} s of [{m.start:.4g}, {min(m.end, float(traj.t[-1])):.4g}]: the field asked for "
                "more and was saturated"
            )
    return tuple(notes)


def check(
    spec: Spec,
    traj: Trajectory | ArrayLike,
    x: ArrayLike | World | None = None,
    world: World | None = None,
    mode: Sequence[str] | None = None,
    *,
    interpolation: Interpolation = "geometric",
    trajectory_name: str | None = None,
) -> Verdict:
    """Check a trajectory against the spec's *original* formula (exact dense-time semantics).

    Two forms: ``check(spec, traj, world)`` with a :class:`~mitlnav.trajectory.Trajectory`, and
    ``check(spec, t, x, world, mode=None)`` with arrays (or data-frame columns): times ``t`` of shape
    (T,), strictly increasing, positions ``x`` of shape (T, n), and optional mode labels. A trace may
    start at any ``t[0]``; it is checked from there. ``interpolation``: see
    :func:`mitlnav.check.verdict.check`. ``trajectory_name`` (the file the trajectory came from) is
    named in errors about it; positions beyond :data:`~mitlnav.world.model.MAX_LENGTH` are refused.

    Raises
    ------
    MitlError
        Arrays of the wrong shape, times that do not increase, non-finite values, fewer than two samples.
    """
    from mitlnav.check.verdict import check as _check
    from mitlnav.trajectory import Trajectory as _Trajectory

    if isinstance(traj, _Trajectory):
        if world is None and isinstance(x, World):
            world = x
        elif x is not None:
            raise MitlError("check(spec, traj, world): a Trajectory comes without separate positions")
    else:
        if isinstance(x, World) or x is None:
            raise MitlError("check(spec, t, x, world): the positions x are missing")
        traj = trajectory_of(traj, x, mode)
    if world is None:
        raise MitlError("check needs the world the spec's names refer to")
    if len(traj.t) < 2:
        raise MitlError(f"a trajectory needs at least two samples to be checked, this one has {len(traj.t)}")
    import numpy as np

    big = float(np.max(np.abs(traj.x))) if traj.x.size else 0.0
    if not big <= MAX_LENGTH:
        raise TrajectoryError(
            f"a position coordinate of {big:g} m is beyond the largest supported length, {MAX_LENGTH:g} m "
            "(distances to the regions are squared)",
            path=trajectory_name,
        )
    try:
        return _check(spec.formula, traj, world, source_text=spec.source.text, interpolation=interpolation)
    except SpecError as e:
        raise (e.with_source(spec.source) if e.source is None else e) from None


def trajectory_of(t: ArrayLike, x: ArrayLike, mode: Sequence[str] | None = None) -> Trajectory:
    """A :class:`~mitlnav.trajectory.Trajectory` from arrays, with the checks a log file gets."""
    import numpy as np

    from mitlnav.trajectory import LABEL_FORMS, parse_mode_label
    from mitlnav.trajectory import Trajectory as _Trajectory

    try:
        ta = np.asarray(t, dtype=float)
        xa = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as e:
        raise MitlError(f"times and positions must be numbers: {e}") from None
    if xa.ndim == 1:
        xa = xa.reshape(-1, 1)
    if ta.ndim != 1 or xa.ndim != 2 or xa.shape[0] != ta.shape[0]:
        raise MitlError(f"t must have shape (T,) and x shape (T, n); got t {ta.shape} and x {xa.shape}")
    if not (bool(np.isfinite(ta).all()) and bool(np.isfinite(xa).all())):
        raise MitlError("times and positions must be finite (no NaN or infinity)")
    if ta.shape[0] > 1 and not bool(np.all(ta[1:] > ta[:-1])):
        k = int(np.argmin(ta[1:] > ta[:-1])) + 1
        raise MitlError(f"times must increase: t[{k}] = {ta[k]!r} after t[{k - 1}] = {ta[k - 1]!r}")
    labels = ("",) * ta.shape[0] if mode is None else tuple("" if m is None else str(m) for m in mode)
    if len(labels) != ta.shape[0]:
        raise MitlError(f"{len(labels)} mode labels for {ta.shape[0]} samples")
    for m in set(labels):
        if m and parse_mode_label(m) is None:
            raise MitlError(f"mode {m!r} is not a mode name (expected {LABEL_FORMS}, or empty)")
    return _Trajectory(ta, xa, labels)


def sweep(
    p: Plan,
    world: World,
    starts: Sequence[Sequence[float]] | NDArray[np.float64],
    *,
    client: Any = None,
    t_final: float | None = None,
    progress: Callable[[int], None] | None = None,
    disturbance: float | None = None,
    disturbance_kind: str | None = None,
    repeats: int = 1,
    seed: int = 0,
) -> SweepTable:
    """Run the plan from every start (rows of ``starts``, shape (N, n)) and check each run.

    The runs use the batch engine (the ``solve_ivp`` simulator's semantics, many starts at once,
    for every robot model and under the world's disturbance); each is checked on the original
    formula. With ``client`` (a ``distributed.Client``) the work is spread over its workers, else it
    runs in this process; the table is the same either way.

    ``disturbance`` (a bound d ≥ 0, m/s) and ``disturbance_kind`` (``random`` or ``constant``)
    override or define the world's ``simulation.disturbance`` (:func:`mitlnav.sweep.with_disturbance`;
    plan with the same world, so that the preflight sees the bound). Under a disturbance every start
    runs ``repeats`` times, repeat r of start i with the disturbance seed
    :func:`mitlnav.sweep.disturbance_seed` (``seed``, i, r) — the world's own seed is not used —
    so a run is the same serially and on any cluster.

    The table has one row per run, start by start (its repeats together), with the columns of
    :data:`mitlnav.sweep.COLUMNS`:

    ================  ==================================================================
    run               row number (0-based)
    start, repeat     the start's number and the run's repeat of it
    disturbance_seed  the seed of the run's w(t) (empty without a disturbance)
    x1 … xn           the start
    outcome           done, violated, stalled or failed (the simulator's)
    cause             deadline, collision, workspace, funnel, stalled, budget, integrator,
                      verdict, start_inside (a start inside a set avoided from t = 0) or
                      undecided; empty when satisfied
    satisfied         the verdict on the original formula (true, false, empty: undecided)
    robustness        the formula's robustness at t0; ``worst``: its least conjunct
    min_clearance     to the obstacles (m, the body's surface); ``nearest``: which one
    peak_speed        the largest speed between samples (m/s)
    tau…              each event time τᵢ (s), empty if it did not occur
    rhs_evaluations   the integrator's work; ``steps``: its accepted steps
    reason            the simulator's one-line reason, or why the verdict failed
    ================  ==================================================================

    ``table.summary()`` gives the satisfied fraction of the runs and of the starts (a start counts
    only when all its repeats are) with 95 % Wilson intervals, the worst robustness, failures by
    cause and the starts to retry.

    Raises
    ------
    mitlnav.sweep.SweepOptionError
        For a bound that is negative or not finite, an unknown kind, repeats that are not a positive
        integer (or more than one without a disturbance), or a negative seed.
    """
    from mitlnav.sweep import run_sweep, with_disturbance

    world = with_disturbance(world, disturbance, disturbance_kind)
    return run_sweep(
        p,
        world,
        starts,
        t_final=t_final if t_final is not None else simulation_horizon(p),
        client=client,
        progress=progress,
        repeats=repeats,
        seed=seed,
    )


def accepted(r: Run, verdict: Verdict) -> bool:
    """A run meets its world's promise: the plan completed (``done``), the original formula is
    satisfied, and its robustness is at least the margin the world asked (``mitlnav simulate`` exits 0)."""
    return r.outcome == "done" and verdict.satisfied is True and verdict.robustness >= r.margin


def __getattr__(name: str) -> Any:
    """``api.Executor`` and ``api.Command`` (:mod:`mitlnav.control.executor`), loaded when asked for."""
    if name in ("Executor", "Command"):
        from mitlnav.control import executor

        return getattr(executor, name)
    raise AttributeError(f"module 'mitlnav.api' has no attribute {name!r}")


def __dir__() -> list[str]:
    """Only what the module exports (its ``__all__``), not the names it uses."""
    return list(__all__)
