"""Sweeps: one plan run from many starts, certified run by run, serially or on a Dask cluster.

Responsibility: ``Plan, World, starts (N, n) → SweepTable`` — the starts (uniform in free space for a
seed, a grid, or a CSV file), their runs by the batch engine (:mod:`mitlnav.control.batch`, the
``solve_ivp`` simulator's semantics), each run's verdict on the original formula
(:class:`mitlnav.check.assess.Assessor`), the table of rows and its summary (satisfied fraction
with a 95 % Wilson interval, worst robustness, failures grouped by cause, the starts to retry).

Runs are independent of how the starts are split into chunks (the engine never couples two
starts, bit for bit), and every limit is counted in work (right-hand-side evaluations), never in
wall time, so a sweep gives the same table serially, on a local cluster or on a remote one.
Under a disturbance (``simulation.disturbance``, or :func:`with_disturbance`) each start is run
``repeats`` times, each run with its own seed drawn from (seed, start, repeat) by
:func:`disturbance_seed`: the disturbance of a run is a function of that seed and t only.

Only this module imports ``distributed`` (Dask).
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from mitlnav import extras
from mitlnav.errors import MitlError
from mitlnav.files import Limit, read_text, strict_float
from mitlnav.world.model import Disturbance, World

if TYPE_CHECKING:
    from mitlnav.control.flows import Outcome
    from mitlnav.plan.result import Plan

__all__ = [
    "COLUMNS",
    "SweepRow",
    "SweepTable",
    "Summary",
    "StartsError",
    "SweepOptionError",
    "with_disturbance",
    "disturbance_seed",
    "uniform_starts",
    "grid_starts",
    "read_starts",
    "run_chunk",
    "run_sweep",
    "wilson",
]

Array = NDArray[np.float64]

#: The columns of a sweep table, in order (``x1 … xn`` and one ``tau…`` per event of the automaton
#: are expanded in :meth:`SweepTable.columns`).
COLUMNS: dict[str, str] = {
    "run": "row number (0-based: start by start, the repeats of a start together)",
    "start": "the start's number (0-based, the order of the starts)",
    "repeat": "the run's repeat of its start (0 … repeats − 1)",
    "disturbance_seed": "the seed of the run's disturbance w(t) (from the sweep's seed, the start and the "
    "repeat); empty without a disturbance",
    "x1 … xn": "the start",
    "outcome": "done (every task completed), violated or stalled (the simulator's outcome); failed: integrator failure",
    "cause": "why the run failed: deadline, collision, workspace, funnel, stalled, budget, integrator, "
    "verdict (done, yet the formula is violated), start_inside (the start lies inside a set avoided from t = 0) "
    "or undecided; empty when satisfied",
    "satisfied": "the verdict on the original formula: true, false or empty (undecided)",
    "robustness": "robustness of the formula at t0 (the least of its conjuncts')",
    "worst": "the conjunct with the least robustness",
    "min_clearance": "minimum clearance to the obstacles over the run (m)",
    "nearest": "the obstacle where the minimum clearance is attained",
    "peak_speed": "the largest speed between consecutive samples (m/s)",
    "tau…": "each event time τᵢ of the plan (s), empty if it did not occur",
    "rhs_evaluations": "integrator work: right-hand-side evaluations (the watchdog's unit)",
    "steps": "accepted integrator steps",
    "reason": "the run's one-line reason: the simulator's, or why the verdict failed after the plan completed",
}

#: The stall watchdog is the simulator's (4 000 evaluations for 1 ms of progress); these bound a sweep.
_Z95 = 1.959963984540054


class StartsError(MitlError):
    """A starts file (or option) that cannot be used: reported with the file and line."""


class SweepOptionError(MitlError):
    """A sweep option that cannot be used (a disturbance bound, a number of repeats, a seed)."""


@dataclass(frozen=True, slots=True)
class SweepRow:
    """One run of a sweep (the columns of :data:`COLUMNS`)."""

    run: int
    start: tuple[float, ...]
    outcome: Outcome
    cause: str
    satisfied: bool | None
    robustness: float
    worst: str
    min_clearance: float
    nearest: str | None
    peak_speed: float
    events: dict[str, float]
    rhs_evaluations: int
    steps: int
    reason: str
    start_index: int = 0
    repeat: int = 0
    disturbance_seed: int | None = None


def wilson(k: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """The Wilson score interval for k successes in n trials (95 % for the default z)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z / d * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True)
class Summary:
    """What a sweep says: how many runs, how many satisfied (with a 95 % Wilson interval), the worst
    robustness and its start, failures grouped by cause and the starts to try again.

    Grouped per start (``starts…``): a start counts as satisfied only when all its ``repeats`` runs
    are; the starts to retry are those with a run not satisfied. Without repeats the two agree.
    """

    runs: int
    satisfied: int
    fraction: float
    interval: tuple[float, float]
    worst_robustness: float
    worst_start: tuple[float, ...] | None
    failures: dict[str, int]
    retry: tuple[tuple[float, ...], ...]
    starts: int = 0
    starts_satisfied: int = 0
    starts_fraction: float = 0.0
    starts_interval: tuple[float, float] = (0.0, 1.0)
    repeats: int = 1
    disturbance: Disturbance | None = None
    feasible: int = 0
    feasible_satisfied: int = 0

    @property
    def feasible_fraction(self) -> float:
        """The satisfied share of the runs whose start is not inside a set avoided from t = 0."""
        return self.feasible_satisfied / self.feasible if self.feasible else 0.0

    def to_json(self) -> dict[str, Any]:
        d = self.disturbance
        return {
            "runs": self.runs,
            "satisfied": self.satisfied,
            "fraction": self.fraction,
            "interval95": list(self.interval),
            "feasible": self.feasible,
            "feasible_satisfied": self.feasible_satisfied,
            "feasible_fraction": self.feasible_fraction,
            "starts": self.starts,
            "starts_satisfied": self.starts_satisfied,
            "starts_fraction": self.starts_fraction,
            "starts_interval95": list(self.starts_interval),
            "repeats": self.repeats,
            "disturbance": None if d is None else {"bound": d.bound, "kind": d.kind},
            "worst_robustness": _num(self.worst_robustness),
            "worst_start": list(self.worst_start) if self.worst_start is not None else None,
            "failures": dict(self.failures),
            "retry": [list(s) for s in self.retry],
        }


@dataclass(frozen=True)
class SweepTable:
    """The rows of a sweep, in the order of the starts, with the plan's event names."""

    rows: tuple[SweepRow, ...]
    dimension: int
    event_names: tuple[str, ...] = field(default=())
    repeats: int = 1
    disturbance: Disturbance | None = None

    def columns(self) -> list[str]:
        """The column names, expanded (``x1``, ``x2``, … and ``tau1``, … for this plan)."""
        head = ["run", "start", "repeat", "disturbance_seed", *(f"x{i + 1}" for i in range(self.dimension))]
        mid = [
            "outcome",
            "cause",
            "satisfied",
            "robustness",
            "worst",
            "min_clearance",
            "nearest",
            "peak_speed",
        ]
        return [*head, *mid, *self.event_names, "rhs_evaluations", "steps", "reason"]

    def records(self) -> list[dict[str, Any]]:
        """One dict per row, keyed by :meth:`columns` (floats as numbers; ``None`` when absent)."""
        out = []
        for r in self.rows:
            d: dict[str, Any] = {
                "run": r.run,
                "start": r.start_index,
                "repeat": r.repeat,
                "disturbance_seed": r.disturbance_seed,
            }
            d.update({f"x{i + 1}": v for i, v in enumerate(r.start)})
            d.update(
                outcome=r.outcome,
                cause=r.cause,
                satisfied=r.satisfied,
                robustness=r.robustness,
                worst=r.worst,
                min_clearance=r.min_clearance,
                nearest=r.nearest,
                peak_speed=r.peak_speed,
            )
            d.update({e: r.events.get(e) for e in self.event_names})
            d.update(rhs_evaluations=r.rhs_evaluations, steps=r.steps, reason=r.reason)
            out.append(d)
        return out

    def per_start(self) -> tuple[Array, Array, NDArray[np.bool_]]:
        """Per start, in start order: the start, its least robustness over its repeats, and whether
        any of its runs is not satisfied."""
        first: dict[int, SweepRow] = {}
        worst: dict[int, float] = {}
        failed: dict[int, bool] = {}
        for r in self.rows:
            i = r.start_index
            first.setdefault(i, r)
            worst[i] = min(worst.get(i, math.inf), r.robustness)
            failed[i] = failed.get(i, False) or r.satisfied is not True
        order = sorted(first)
        return (
            np.array([first[i].start for i in order], dtype=float).reshape(len(order), self.dimension),
            np.array([worst[i] for i in order], dtype=float),
            np.array([failed[i] for i in order], dtype=bool),
        )

    def summary(self) -> Summary:
        n = len(self.rows)
        k = sum(1 for r in self.rows if r.satisfied is True)
        worst = min(self.rows, key=lambda r: r.robustness) if self.rows else None
        failures = Counter(r.cause for r in self.rows if r.satisfied is not True)
        starts, _, failed = self.per_start()
        ns, ks = len(starts), int(np.sum(~failed))
        feasible = [r for r in self.rows if r.cause != "start_inside"]
        return Summary(
            n,
            k,
            k / n if n else 0.0,
            wilson(k, n),
            worst.robustness if worst else math.inf,
            worst.start if worst else None,
            dict(failures.most_common()),
            tuple(tuple(float(v) for v in s) for s in starts[failed]),
            ns,
            ks,
            ks / ns if ns else 0.0,
            wilson(ks, ns),
            self.repeats,
            self.disturbance,
            len(feasible),
            sum(1 for r in feasible if r.satisfied is True),
        )

    def to_csv(self) -> str:
        """The table as CSV text (header :meth:`columns`; empty cells for absent values)."""
        buf = io.StringIO()
        wr = csv.writer(buf, lineterminator="\n")
        cols = self.columns()
        wr.writerow(cols)
        for d in self.records():
            wr.writerow([_cell(d[c]) for c in cols])
        return buf.getvalue()

    def retry_csv(self) -> str:
        """The starts of the runs that were not satisfied, as a CSV that :func:`read_starts` takes back."""
        buf = io.StringIO()
        wr = csv.writer(buf, lineterminator="\n")
        wr.writerow([f"x{i + 1}" for i in range(self.dimension)])
        for s in self.summary().retry:
            wr.writerow([repr(float(v)) for v in s])
        return buf.getvalue()


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")
    return str(v)


def _num(v: float) -> float | str:
    return v if math.isfinite(v) else ("inf" if v > 0 else "-inf")


# ---------------------------------------------------------------------------------------------------
# Starts


def _free(world: World, x: Array) -> NDArray[np.bool_]:
    """Rows of ``x`` strictly inside the workspace and outside every (closed) obstacle."""
    ok: NDArray[np.bool_] = np.sqrt(np.sum(x * x, axis=1)) < world.workspace_radius
    for ob in world.obstacles.values():
        d = x - np.asarray(ob.ball.center, dtype=float)
        ok &= np.sqrt(np.sum(d * d, axis=1)) > ob.ball.radius
    result: NDArray[np.bool_] = ok
    return result


#: The most starts one sweep runs (a uniform draw or a lattice).
MAX_STARTS = 2_000_000


def uniform_starts(world: World, n: int, seed: int = 0) -> Array:
    """``n`` starts uniform in the free space (the workspace ball minus the obstacles), for ``seed``."""
    if n < 1:
        raise StartsError(f"--starts {n}: the number of starts must be at least 1")
    if n > MAX_STARTS:
        raise StartsError(f"--starts {n}: more than {MAX_STARTS} starts are too many for one sweep")
    if seed < 0:
        raise StartsError(f"--seed {seed}: the seed must be a non-negative integer")
    rng = np.random.default_rng(seed)
    r, dim = world.workspace_radius, world.dimension
    out: list[Array] = []
    have = 0
    for _ in range(10_000):
        x = rng.uniform(-r, r, size=(max(64, 2 * (n - have)), dim))
        x = x[_free(world, x)]
        out.append(x)
        have += len(x)
        if have >= n:
            return np.concatenate(out)[:n]
    raise StartsError("the free space is too small to draw starts from (obstacles fill the workspace)")


def grid_starts(world: World, step: float) -> Array:
    """The lattice points ``step`` apart in the free space (row-major, from the most negative corner)."""
    if not (math.isfinite(step) and step > 0):
        raise StartsError(f"--grid {step:g}: the grid step must be a positive number")
    r, dim = world.workspace_radius, world.dimension
    if not r / step < MAX_STARTS:  # also a ratio that overflows to inf (a subnormal step)
        raise StartsError(
            f"--grid {step:g}: more than {MAX_STARTS} lattice points are too many; use a larger step"
        )
    k = int(math.floor(r / step))
    if (2 * k + 1) ** dim > MAX_STARTS:
        raise StartsError(
            f"--grid {step:g}: {(2 * k + 1) ** dim} lattice points are too many; use a larger step"
        )
    axis = np.arange(-k, k + 1) * step
    pts = np.stack(np.meshgrid(*([axis] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    pts = pts[_free(world, pts)]
    if len(pts) == 0:
        raise StartsError(f"--grid {step:g}: no lattice point lies in the free space")
    return pts


#: A starts file: a million 3-D starts take about 60 MiB.
STARTS_LIMIT = Limit("starts", 128 * 1024 * 1024)


def read_starts(path: Path, world: World) -> Array:
    """Starts from a CSV file: a header with ``x1 … xn`` (other columns are ignored, so a sweep's own
    table or retry file can be read back), one start per row, finite and in free space."""
    text = read_text(path, STARTS_LIMIT, what="starts file")
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        rows = list(reader)
    except csv.Error as e:  # a field over csv's size limit, a NUL byte, a stray quote
        raise StartsError(f"{path}:{reader.line_num}: not a CSV row ({e})") from None
    if not rows or not any(c.strip() for c in rows[0]):
        raise StartsError(f"{path}: empty starts file; expected a header x1,…,x{world.dimension}")
    header = [c.strip() for c in rows[0]]
    want = [f"x{i + 1}" for i in range(world.dimension)]
    missing = [w for w in want if w not in header]
    if missing:
        raise StartsError(
            f"{path}:1: the header lacks {', '.join(missing)} (a {world.dimension}-D world needs columns "
            f"{', '.join(want)})"
        )
    cols = [header.index(w) for w in want]
    out: list[list[float]] = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        vals: list[float] = []
        for c in cols:
            cell = row[c].strip() if c < len(row) else ""
            try:
                v = strict_float(cell)
            except (ValueError, TypeError):
                v = math.nan
            if not math.isfinite(v):
                raise StartsError(f"{path}:{line}: {header[c]} = {cell!r} is not a finite number")
            vals.append(v)
        x = np.array([vals])
        if not _free(world, x)[0]:
            raise StartsError(
                f"{path}:{line}: start {vals} is not in the free space (inside an obstacle or outside the workspace)"
            )
        out.append(vals)
    if not out:
        raise StartsError(f"{path}: no starts (only a header)")
    return np.array(out, dtype=float)


# ---------------------------------------------------------------------------------------------------
# Disturbances and repeats

#: The kinds of ``--disturbance-kind`` (the world file's ``simulation.disturbance.kind``).
DISTURBANCE_KINDS = ("random", "constant")
#: The most repeats of one start.
MAX_REPEATS = 100_000


def with_disturbance(world: World, bound: float | None, kind: str | None = None) -> World:
    """``world`` with its ``simulation.disturbance`` bound (and kind) replaced, or defined.

    The kind is ``kind``, else the world's, else ``random``; a constant drift keeps the world's
    ``direction`` (else it is drawn from each run's seed). ``bound = 0`` means no disturbance.

    Raises
    ------
    SweepOptionError
        For a bound that is negative, NaN or infinite, an unknown kind, or a kind without a bound.
    """
    if bound is None and kind is None:
        return world
    if bound is not None and not (math.isfinite(bound) and bound >= 0.0):
        raise SweepOptionError(
            f"--disturbance {bound:g}: the disturbance bound ‖w‖ ≤ D must be a finite number ≥ 0 (m/s)"
        )
    if bound is not None and bound > 1e100:
        raise SweepOptionError(f"--disturbance {bound:g}: too large a bound")
    if kind is not None and kind not in DISTURBANCE_KINDS:
        raise SweepOptionError(f"--disturbance-kind {kind}: the kinds are {', '.join(DISTURBANCE_KINDS)}")
    d = world.simulation.disturbance
    if bound is None:
        if d is None:
            raise SweepOptionError(
                f"--disturbance-kind {kind} needs --disturbance D: the world defines no simulation.disturbance"
            )
        bound = d.bound
    new_kind = kind if kind is not None else d.kind if d is not None else "random"
    direction = d.direction if d is not None and d.kind == new_kind else None
    dist = Disturbance(
        float(bound), "constant" if new_kind == "constant" else "random", d.seed if d else 0, direction
    )
    return replace(world, simulation=replace(world.simulation, disturbance=dist))


def disturbed(world: World) -> bool:
    """True when the world's runs fly a disturbance (a ``simulation.disturbance`` with a bound > 0)."""
    d = world.simulation.disturbance
    return d is not None and d.bound > 0.0


def disturbance_seed(seed: int, start: int, repeat: int) -> int:
    """The seed of the disturbance of repeat ``repeat`` of start ``start`` in a sweep seeded ``seed``:
    numpy's ``SeedSequence`` of the three (distinct triples give independent streams), as 32 bits."""
    return int(np.random.SeedSequence([seed, start, repeat]).generate_state(1, np.uint32)[0])


def check_repeats(repeats: int, world: World, starts: int | None = None) -> None:
    """Refuse a number of repeats that is not a positive integer, too many runs, or repeats of runs
    that would be identical (no disturbance)."""
    if isinstance(repeats, bool) or not isinstance(repeats, (int, np.integer)):
        raise SweepOptionError(f"--repeats {repeats!r}: the number of repeats must be an integer")
    if repeats < 1:
        raise SweepOptionError(f"--repeats {repeats}: the number of repeats must be at least 1")
    if repeats > MAX_REPEATS:
        raise SweepOptionError(f"--repeats {repeats}: more than {MAX_REPEATS} repeats per start are too many")
    if repeats > 1 and not disturbed(world):
        raise SweepOptionError(
            f"--repeats {repeats}: without a disturbance every repeat of a start is the same run; "
            "give --disturbance D (or a simulation.disturbance in the world)"
        )
    if starts is not None and starts * repeats > MAX_STARTS:
        raise SweepOptionError(
            f"--repeats {repeats}: {starts} starts × {repeats} repeats are more than {MAX_STARTS} runs"
        )


def check_seed(seed: int) -> None:
    """Refuse a seed the starts draw and :func:`disturbance_seed` cannot take."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SweepOptionError(f"--seed {seed}: the seed must be a non-negative integer")


# ---------------------------------------------------------------------------------------------------
# Runs


def run_chunk(
    plan: Plan,
    world: World,
    t_final: float,
    first: int,
    starts: Array,
    engine: str = "auto",
    labels: tuple[Sequence[int], Sequence[int], Sequence[int] | None] | None = None,
) -> list[SweepRow]:
    """Run and assess the starts ``starts`` (rows ``first``, ``first + 1``, … of the sweep): a worker's task.

    ``labels`` are the rows' start numbers, repeats and disturbance seeds (``None``: start
    ``first + j``, repeat 0, the world's own disturbance seed)."""
    from mitlnav.check.assess import Assessor
    from mitlnav.control.batch import simulate_batch

    if labels is None:
        labels = (range(first, first + len(starts)), [0] * len(starts), None)
    start_ids, repeat_ids, seeds = labels
    runs = simulate_batch(
        plan.automaton, world, starts, t_final=t_final, engine=engine, disturbance_seeds=seeds
    )
    assess = Assessor(plan.spec.formula, world)
    avoided_at_start = _avoided_at_start(plan, world)
    rows = []
    for j, r in enumerate(runs):
        a = assess(r.trajectory, r.obstacle_minima)
        cause, reason = _cause(r, a, _inside(world, avoided_at_start, starts[j]), world)
        rows.append(
            SweepRow(
                first + j,
                tuple(float(v) for v in starts[j]),
                r.outcome,
                cause,
                a.satisfied,
                a.robustness,
                a.worst,
                r.min_clearance,
                r.nearest_obstacle,
                r.peak_speed,
                dict(r.events),
                r.rhs_evaluations,
                r.steps,
                reason,
                int(start_ids[j]),
                int(repeat_ids[j]),
                None if seeds is None else int(seeds[j]),
            )
        )
    return rows


def _avoided_at_start(plan: Plan, world: World) -> tuple[str, ...]:
    """The regions the plan's first mode avoids (from t = 0): a start inside one fails at once."""
    first = next(iter(plan.automaton.modes()), None)
    if first is None:
        return ()
    return tuple(n for n in first.invariant.free_of if n in world.regions)


def _inside(world: World, names: tuple[str, ...], x: Array) -> str | None:
    """The first of ``names`` whose (closed) ball holds ``x``, else the first obstacle the body at ``x``
    overlaps (an obstacle is avoided from t = 0 too, and its clearance is the body's surface's: a
    start drawn in the free space of the point may leave no room for the body's radius)."""
    for n in names:
        ball = world.ball(n)
        if math.dist(x, ball.center) <= ball.radius:
            return n
    body = world.robot.radius
    if body > 0.0:
        for n, ob in world.obstacles.items():
            if math.dist(x[: len(ob.ball.center)], ob.ball.center) <= ob.ball.radius + body:
                return n
    return None


def _cause(run: Any, a: Any, inside: str | None, world: World) -> tuple[str, str]:
    """A row's ``cause`` and ``reason``: ``start_inside`` when the start lies inside a set avoided from
    t = 0, or the body there overlaps an obstacle (no plan can meet the mission from there: such a
    start is reported apart, whatever the run did), else the simulator's, unless the run completed and the verdict failed (``verdict``)."""
    if a.satisfied is True:
        return "", run.reason
    if inside is not None:
        return (
            "start_inside",
            (
                f"the body at the start overlaps {inside}: {a.worst} fails at once"
                if inside in world.obstacles
                else f"the start lies inside {inside}, which is avoided from t = 0: {a.worst} fails at once"
            ),
        )
    if run.cause:
        return run.cause, run.reason
    if a.satisfied is None:
        return "undecided", f"{run.reason}, but the trace is too short to decide {a.worst}"
    return "verdict", f"the plan completed, but the formula is violated: {a.worst} fails"


#: The most starts of one chunk: a chunk's samples (about 50 kB a run on the paper world) are in memory
#: together until its trajectories are assembled.
MAX_CHUNK = 2500


def _chunks(n: int, workers: int, size: int | None = None) -> list[tuple[int, int]]:
    """Split n starts into chunks: two per worker (some balance, some progress), as large as memory allows
    (the lockstep engine pays a fixed cost per step of a chunk, as many steps as its longest run takes:
    on the paper world 2 500 starts a chunk cost 13 % less per run than 1 250). Results do not depend on it."""
    if size is None:
        size = max(128, min(MAX_CHUNK, math.ceil(n / max(1, 2 * workers))))
    return [(a, min(n, a + size)) for a in range(0, n, size)]


def run_sweep(
    plan: Plan,
    world: World,
    starts: Sequence[Sequence[float]] | Array,
    *,
    t_final: float,
    client: Any = None,
    progress: Callable[[int], None] | None = None,
    engine: str = "auto",
    chunk: int | None = None,
    repeats: int = 1,
    seed: int = 0,
) -> SweepTable:
    """Run the plan from every start and assess each run; on ``client`` (a ``distributed.Client``)
    when given, else in this process. ``progress(k)`` is called as k more runs finish; ``chunk``
    overrides the number of runs per task (the table does not depend on it).

    Under the world's disturbance each start runs ``repeats`` times, repeat r of start i with the
    disturbance seed :func:`disturbance_seed` (seed, i, r); the rows are start by start."""
    x0 = np.asarray(starts, dtype=float)
    if x0.ndim != 2 or x0.shape[1] != world.dimension or len(x0) == 0:
        raise StartsError(f"starts must be a non-empty array of shape (N, {world.dimension}), got {x0.shape}")
    check_repeats(repeats, world, len(x0))
    check_seed(seed)
    events = tuple(e for e in plan.automaton.E if e not in ("elapsed", "violation"))
    start_ids = np.repeat(np.arange(len(x0)), repeats)
    repeat_ids = np.tile(np.arange(repeats), len(x0))
    x_runs = x0[start_ids] if repeats > 1 else x0
    seeds: list[int] | None = None
    if disturbed(world):
        seeds = [disturbance_seed(seed, int(i), int(r)) for i, r in zip(start_ids, repeat_ids, strict=True)]

    def labels(a: int, b: int) -> tuple[list[int], list[int], list[int] | None]:
        return (
            start_ids[a:b].tolist(),
            repeat_ids[a:b].tolist(),
            None if seeds is None else seeds[a:b],
        )

    rows: list[SweepRow] = []
    if client is None:
        for a, b in _chunks(len(x_runs), 1, chunk):
            rows.extend(run_chunk(plan, world, t_final, a, x_runs[a:b], engine, labels(a, b)))
            if progress is not None:
                progress(b - a)
    else:
        from distributed import as_completed

        workers = max(1, len(client.scheduler_info().get("workers", {})))
        plan_f, world_f = client.scatter([plan, world], broadcast=True)
        futures = [
            client.submit(
                run_chunk, plan_f, world_f, t_final, a, x_runs[a:b], engine, labels(a, b), pure=False
            )
            for a, b in _chunks(len(x_runs), workers, chunk)
        ]
        parts: list[list[SweepRow]] = []
        for fut in as_completed(futures):
            part = fut.result()
            parts.append(part)
            if progress is not None:
                progress(len(part))
        for part in sorted(parts, key=lambda p: p[0].run):
            rows.extend(part)
    d = world.simulation.disturbance if disturbed(world) else None
    return SweepTable(tuple(rows), world.dimension, events, repeats, d)


def local_client(workers: int) -> Any:
    """A ``distributed`` client on a new in-process ``LocalCluster`` of ``workers`` single-threaded processes."""
    extras.require("dask", f"--workers {workers}: a local Dask cluster")
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=50
    )
    return Client(cluster)


def remote_client(address: str) -> Any:
    """A ``distributed`` client connected to the scheduler at ``address`` (tcp://host:port)."""
    extras.require("dask", f"--scheduler {address}: a Dask cluster")
    from distributed import Client

    try:
        return Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as e:  # ValueError: not an address (no port, bad scheme)
        raise MitlError(f"--scheduler {address}: cannot connect to a Dask scheduler there ({e})") from None


def max_workers() -> int:
    """The most local worker processes a sweep may start: four per core this process may use."""
    return 4 * default_workers()


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


#: Sweeps this small run in the calling process: a local cluster's start-up would cost more.
SERIAL_BELOW = 256


def close_client(client: Any, *, local: bool) -> None:
    """Close a client (and its local cluster, when this process started it)."""
    cluster = getattr(client, "cluster", None) if local else None
    client.close()
    if cluster is not None:
        cluster.close()


def check_table_path(path: Path) -> None:
    """Refuse a table path this installation cannot write (before any work is done)."""
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return
    if suffix == ".parquet":
        extras.require("logs", f"--out {path}: writing Parquet (or write a .csv table)")
        return
    raise MitlError(
        f"--out {path}: the table is written as .csv or .parquet, not {suffix or 'a file without suffix'}"
    )


def write_table(table: SweepTable, path: Path, shown: Path) -> None:
    """Write the table to ``path`` as CSV, or as Parquet when ``shown`` (the user's name) ends in .parquet."""
    if shown.suffix.lower() == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        cols = table.columns()
        recs = table.records()
        pq.write_table(pa.table({c: [r[c] for r in recs] for c in cols}), str(path))
    else:
        Path(path).write_text(table.to_csv(), encoding="utf-8")


def json_rows(table: SweepTable) -> list[list[Any]]:
    """The rows as lists in :meth:`SweepTable.columns` order, non-finite numbers as strings."""
    cols = table.columns()
    out = []
    for d in table.records():
        out.append([_num(d[c]) if isinstance(d[c], float) else d[c] for c in cols])
    return out


def _pct(v: float) -> str:
    return f"{100.0 * v:.2f} %"


def summary_text(world: str, table: SweepTable, how: str, where: str, elapsed: float) -> str:
    """The human summary of a sweep."""
    s = table.summary()
    lines = [f"sweep of {world}: {s.runs} runs (starts {how}) {where}, {elapsed:.1f} s"]
    d = s.disturbance
    if d is not None:
        lines.append(
            f"  disturbance {d.kind}, ‖w‖ ≤ {d.bound:g} m/s; {s.repeats} run{'s' if s.repeats > 1 else ''} "
            f"per start, each with its own seed"
        )
    lines.append("")
    if s.repeats > 1:
        lines.append(
            f"  satisfied starts  {s.starts_satisfied} / {s.starts} = {_pct(s.starts_fraction)}"
            f"   (95 % Wilson interval {_pct(s.starts_interval[0])} – {_pct(s.starts_interval[1])};"
            f" a start counts when all its {s.repeats} runs are)"
        )
    lines.append(
        f"  satisfied{' runs   ' if s.repeats > 1 else '        '} {s.satisfied} / {s.runs} = {_pct(s.fraction)}"
        f"   (95 % Wilson interval {_pct(s.interval[0])} – {_pct(s.interval[1])})"
    )
    if s.feasible < s.runs:
        lines.append(
            f"  of feasible runs  {s.feasible_satisfied} / {s.feasible} = {_pct(s.feasible_fraction)}"
            f"   ({s.runs - s.feasible} start{'s' if s.runs - s.feasible != 1 else ''} inside a set avoided "
            "from t = 0, reported apart: start_inside)"
        )
    if s.worst_start is not None:
        worst = min(table.rows, key=lambda r: r.robustness)
        rep_text = f", repeat {worst.repeat}" if s.repeats > 1 else ""
        lines.append(
            f"  worst robustness  {s.worst_robustness:.4g} from start {[round(v, 4) for v in s.worst_start]}"
            f" (run {worst.run}{rep_text}: {worst.outcome}{', ' + worst.worst if worst.worst else ''})"
        )
    lines.append(f"  evaluations       {sum(r.rhs_evaluations for r in table.rows)} right-hand sides in all")
    if s.failures:
        lines.append("")
        lines.append("  failures by cause:")
        for cause, n in s.failures.items():
            lines.append(f"    {cause:<12} {n:>7}")
        lines.append(f"  {len(s.retry)} starts to retry (--retry FILE writes them for --starts-file)")
    return "\n".join(lines)


def __dir__() -> list[str]:
    """Only what the module exports (its ``__all__``), not the names it uses."""
    return list(__all__)
