"""Worlds: the workspace ball, obstacles, regions with their tasks, and controller options.

Responsibility: the world value (immutable) and its loading and validation from YAML
(DESIGN.md, World files). Geometry that several stages need (r̄ of Prop. 5 over a family of
balls, the per-mode preflight warnings) lives here too. Input: a YAML file or mapping; output:
:class:`World`.
"""

from __future__ import annotations

import difflib
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mitlnav.errors import WorldError, caret

__all__ = [
    "Ball",
    "Circle",
    "Converge",
    "Hold",
    "Task",
    "Region",
    "Obstacle",
    "Phase",
    "ControllerOptions",
    "SimulationOptions",
    "World",
    "MITL_KEYWORDS",
    "Separation",
    "load_world",
    "world_from_mapping",
    "separation",
    "check_mode_sets",
    "mode_delta",
]

#: Words a name may not be: the operator spellings of DESIGN.md (Spec files) and the spec's ``let``.
MITL_KEYWORDS = frozenset(
    {
        "F",
        "G",
        "U",
        "true",
        "false",
        "not",
        "and",
        "or",
        "implies",
        "until",
        "always",
        "eventually",
        "let",
        "inf",
    }
)

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_NUMERIC = re.compile(r"\s*[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)(e[-+]?[0-9]+)?\s*", re.IGNORECASE)


@dataclass(frozen=True, slots=True)
class Ball:
    """A closed ball ``{x : ‖x − center‖ ≤ radius}`` (paper eq. 2, Def. 5)."""

    center: tuple[float, ...]
    radius: float


@dataclass(frozen=True, slots=True)
class Circle:
    """Task: circle the centre at the activation distance (Section V, task A)."""

    speed: float = 2.0
    direction: str = "clockwise"  # or "counterclockwise"


@dataclass(frozen=True, slots=True)
class Converge:
    """Task: finite-time convergence to the centre, ``u = −k‖e‖^{-1/2} e`` (Section V, task B)."""

    gain: float = 0.9428090415820634  # (2/3)√2, the paper's k_b


@dataclass(frozen=True, slots=True)
class Hold:
    """Task: stay where the robot is (``u = 0`` plus obstacle fields)."""


Task = Circle | Converge | Hold


@dataclass(frozen=True, slots=True)
class Region:
    """A region proposition p ∈ P (Def. 5), with the task of its q ∈ Q (Def. 6, Assumption 4), if any."""

    name: str
    ball: Ball
    task: Task | None = None


@dataclass(frozen=True, slots=True)
class Obstacle:
    """An obstacle O_i (eq. 2): avoided in every mode, always checked."""

    name: str
    ball: Ball


@dataclass(frozen=True, slots=True)
class Phase:
    """A per-region override of the u_γ parameters (eqs. 7–9), e.g. the CDC paper's values."""

    rho0: float
    rho_inf: float
    l: float  # noqa: E741 - the paper's symbol


@dataclass(frozen=True, slots=True)
class ControllerOptions:
    """Controller parameters (DESIGN.md `controller:`); ``delta=None`` means auto = 0.9·r̄ per mode.

    ``band`` switches on the widened Mᵢ band of algorithms.md F3 (see
    :class:`mitlnav.controllers.Repel`); it is on by default.
    """

    k: float = 1.0
    delta: float | None = None
    margin: float = 1e-3
    phases: dict[str, Phase] = field(default_factory=dict)
    band: bool = True


@dataclass(frozen=True, slots=True)
class SimulationOptions:
    """Integrator settings and watchdogs (DESIGN.md `simulation:`)."""

    rtol: float = 1e-8
    atol: float = 1e-10
    max_step: float = 0.05
    max_rhs_evaluations: int = 2_000_000
    max_wall_time: float = 60.0


@dataclass(frozen=True, slots=True)
class World:
    """A validated world: everything the planner, the simulator and the monitor need besides the formula.

    ``formula_text`` is the spec's text and ``spec_name`` the name to show in diagnostics (the spec
    file's path, or ``"<path>:formula"`` for an inline ``formula:``).
    """

    workspace_radius: float
    start: tuple[float, ...]
    regions: dict[str, Region]
    obstacles: dict[str, Obstacle]
    controller: ControllerOptions = field(default_factory=ControllerOptions)
    simulation: SimulationOptions = field(default_factory=SimulationOptions)
    formula_text: str = ""
    spec_name: str = "<spec>"
    path: Path | None = None

    @property
    def dimension(self) -> int:
        """The workspace dimension n = len(start) >= 2."""
        return len(self.start)

    def ball(self, name: str) -> Ball:
        """The ball of a region or an obstacle, by name."""
        if name in self.regions:
            return self.regions[name].ball
        return self.obstacles[name].ball

    @property
    def names(self) -> tuple[str, ...]:
        """Every region and obstacle name, regions first, in file order."""
        return (*self.regions, *self.obstacles)


# ---------------------------------------------------------------------------------------------------
# Geometry (Prop. 5)


@dataclass(frozen=True, slots=True)
class Separation:
    """The separation r̄ of Prop. 5 over a named family of balls, and what binds it.

    ``binding`` is the pair ``(a, b)`` when the bound ``(‖p_a − p_b‖ − r_a − r_b)/2`` is the
    smallest, or ``(a,)`` when the workspace-boundary bound ``(r_W − ‖p_a‖ − r_a)/2`` is; it is
    ``()`` for an empty family (then ``r_bar`` is ``inf``). ``r_bar ≤ 0`` means two balls overlap
    (or touch) or a ball leaves the workspace.
    """

    r_bar: float
    binding: tuple[str, str] | tuple[str] | tuple[()]

    def describe(self) -> str:
        """``"binding pair O2–O9"`` or ``"binding set O7 against the workspace boundary"``."""
        if len(self.binding) == 2:
            return f"binding pair {self.binding[0]}–{self.binding[1]}"
        if len(self.binding) == 1:
            return f"binding set {self.binding[0]} against the workspace boundary"
        return "no sets"


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
    return math.dist(a, b)


def _norm(a: Sequence[float]) -> float:
    return math.hypot(*a)


def separation(balls: Mapping[str, Ball], workspace_radius: float) -> Separation:
    """The largest r̄ with ``‖pᵢ − pⱼ‖ ≥ rᵢ + rⱼ + 2r̄`` and ``r_W − ‖pᵢ‖ ≥ rᵢ + 2r̄`` (Prop. 5, eq. 29).

    Prop. 5 states the inequalities strictly, so an admissible δ must satisfy ``0 < δ < r_bar``.
    Ties are broken by order: the first binding pair in the mapping's order wins (for Table I,
    O2–O9 before its mirror O3–O10).

    >>> s = separation({"a": Ball((0.0, 0.0), 1.0), "b": Ball((3.0, 0.0), 1.0)}, 10.0)
    >>> s.r_bar, s.binding
    (0.5, ('a', 'b'))
    """
    items = list(balls.items())
    best = math.inf
    binding: tuple[str, str] | tuple[str] | tuple[()] = ()
    for i, (name_i, ball_i) in enumerate(items):
        for name_j, ball_j in items[i + 1 :]:
            bound = (_dist(ball_i.center, ball_j.center) - ball_i.radius - ball_j.radius) / 2.0
            if bound < best:
                best, binding = bound, (name_i, name_j)
    for name_i, ball_i in items:
        bound = (workspace_radius - _norm(ball_i.center) - ball_i.radius) / 2.0
        if bound < best:
            best, binding = bound, (name_i,)
    return Separation(best, binding)


def _positive_separation(balls: Mapping[str, Ball], workspace_radius: float) -> Separation:
    """:func:`separation` over the pairs that do not overlap (the smallest *positive* bound)."""
    items = list(balls.items())
    best = math.inf
    binding: tuple[str, str] | tuple[str] | tuple[()] = ()
    for i, (name_i, ball_i) in enumerate(items):
        for name_j, ball_j in items[i + 1 :]:
            bound = (_dist(ball_i.center, ball_j.center) - ball_i.radius - ball_j.radius) / 2.0
            if 0.0 < bound < best:
                best, binding = bound, (name_i, name_j)
    for name_i, ball_i in items:
        bound = (workspace_radius - _norm(ball_i.center) - ball_i.radius) / 2.0
        if 0.0 < bound < best:
            best, binding = bound, (name_i,)
    return Separation(best, binding)


def _avoided_balls(world: World, avoided: Iterable[str]) -> dict[str, Ball]:
    balls: dict[str, Ball] = {}
    for name in avoided:
        if name not in world.regions and name not in world.obstacles:
            raise KeyError(f"unknown region or obstacle {name!r}")
        balls[name] = world.ball(name)
    return balls


def mode_delta(world: World, avoided: Sequence[str], goal: str | None = None) -> float:
    """The δ of eq. (29) for one mode: the user's ``controller.delta``, or auto.

    Auto (``delta: auto``) is ``0.9·min(r̄, c_goal)`` where r̄ is the separation of the avoided
    family (Prop. 5) and ``c_goal`` the clearance of the goal centre from the avoided sets, so
    that the goal lies outside every δ-shell (algorithms.md §6.3). Where avoided sets overlap
    (r̄ ≤ 0, the paper's B against O1/O2), no δ satisfies Prop. 5; the smallest positive
    pairwise bound is used instead so the run can still go ahead (``check_mode_sets`` warns).
    Falls back to ``0.9·r_W/2`` when nothing is avoided.
    """
    if world.controller.delta is not None:
        return world.controller.delta
    balls = _avoided_balls(world, avoided)
    candidates = [_positive_separation(balls, world.workspace_radius).r_bar]
    if goal is not None:
        centre = world.ball(goal).center
        clearances = [_dist(centre, b.center) - b.radius for n, b in balls.items() if n != goal]
        candidates += [c for c in clearances if c > 0.0]
    bound = min(candidates)
    if not math.isfinite(bound):
        bound = world.workspace_radius / 2.0
    return 0.9 * bound


def check_mode_sets(world: World, avoided: Sequence[str], goal: str | None = None) -> list[str]:
    """Preflight warnings for one mode that avoids ``avoided`` at once while heading for ``goal``.

    Checks, in order: avoided sets that overlap (the sphere-world Assumption 2 fails for the
    family), ``δ ≥ r̄`` (Prop. 5; names the binding pair), the goal centre inside an avoided
    set or its δ-shell (u_β then acts at x_d, where ∇β is discontinuous, algorithms §1.3), and
    the goal region overlapping an avoided set. Returns plain strings; the caller prints them.
    """
    balls = _avoided_balls(world, avoided)
    warnings: list[str] = []
    items = list(balls.items())
    for i, (name_a, a) in enumerate(items):
        for name_b, b in items[i + 1 :]:
            dist = _dist(a.center, b.center)
            if dist <= a.radius + b.radius:
                warnings.append(
                    f"avoided sets {name_a} and {name_b} overlap (centre distance {dist:.4g} ≤ "
                    f"{a.radius + b.radius:.4g}): the sphere-world assumption (Assumption 2) fails "
                    "for this mode and the robot can be trapped where their boundaries meet"
                )
    sep = separation(balls, world.workspace_radius)
    delta = mode_delta(world, avoided, goal)
    if items and sep.r_bar > 0.0 and delta >= sep.r_bar:
        warnings.append(
            f"δ = {delta:.4g} ≥ r̄ = {sep.r_bar:.4f} ({sep.describe()}): Prop. 5 needs 0 < δ < r̄, "
            "so its collision-avoidance guarantee does not hold in this mode"
        )
    elif items and sep.r_bar <= 0.0:
        rest = _positive_separation(balls, world.workspace_radius)
        if rest.binding and delta >= rest.r_bar:
            warnings.append(
                f"δ = {delta:.4g} ≥ r̄ = {rest.r_bar:.4f} ({rest.describe()}, not counting the "
                "overlapping sets): Prop. 5 needs 0 < δ < r̄"
            )
    if goal is not None:
        g = world.ball(goal)
        inside: list[str] = []
        shells: list[str] = []
        overlaps: list[str] = []
        for name, b in items:
            if name == goal:
                continue
            dist = _dist(g.center, b.center)
            if dist <= b.radius:
                inside.append(name)
            elif dist < b.radius + delta:
                shells.append(f"{name} ({dist - b.radius:.4g} from its surface)")
            if dist <= g.radius + b.radius:
                overlaps.append(f"{name} (centre distance {dist:.4g} ≤ {g.radius + b.radius:.4g})")
        if inside:
            warnings.append(f"the centre of goal {goal} lies inside avoided set(s) {', '.join(inside)}")
        if shells:
            warnings.append(
                f"the centre of goal {goal} lies in the δ-shell (δ = {delta:.4g}) of {', '.join(shells)}: "
                "u_β acts at the goal, where ∇β is discontinuous"
            )
        if overlaps:
            warnings.append(f"goal region {goal} overlaps avoided set(s) {', '.join(overlaps)}")
    return warnings


# ---------------------------------------------------------------------------------------------------
# Loading


class _Loader(yaml.SafeLoader):
    """A safe loader that rejects duplicate keys (PyYAML silently keeps the last one)."""


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    seen: dict[Any, yaml.Node] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            duplicate = key in seen
        except TypeError:  # unhashable key: let the base constructor report it
            break
        if duplicate:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping",
                node.start_mark,
                f"duplicate key {key!r}",
                key_node.start_mark,
            )
        seen[key] = key_node
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_world(path: str | os.PathLike[str]) -> World:
    """Read and validate a world file (DESIGN.md, World files).

    Raises
    ------
    WorldError
        If the file cannot be read, is not valid YAML (with line and column), or fails the schema
        or the geometric validation (with the key path, e.g. ``regions.A.radius``).
    """
    p = Path(path)
    shown = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WorldError("world file not found", path=shown) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise WorldError(f"cannot read world file: {exc}", path=shown) from None
    try:
        data = yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if mark is None:
            raise WorldError(f"invalid YAML: {problem}", path=shown) from None
        line, col = mark.line + 1, mark.column + 1
        reason = f"invalid YAML at line {line}, column {col}: {problem}\n{caret(text, line, col)}"
        raise WorldError(reason, path=f"{shown}:{line}:{col}") from None
    except yaml.YAMLError as exc:
        raise WorldError(f"invalid YAML: {exc}", path=shown) from None
    return world_from_mapping(data, path=p, base_dir=p.parent)


def world_from_mapping(
    data: Any,
    *,
    path: str | os.PathLike[str] | None = None,
    base_dir: str | os.PathLike[str] | None = None,
) -> World:
    """Validate a parsed world mapping and build the :class:`World`.

    ``path`` is the name shown in errors (and, as a :class:`Path`, stored in ``World.path``);
    ``base_dir`` resolves a relative ``spec:`` (default: the directory of ``path``, else the cwd).
    """
    shown = str(path) if path is not None else "<world>"
    if base_dir is None:
        base_dir = Path(path).parent if path is not None else Path.cwd()
    world_path = Path(path) if path is not None else None
    return _Builder(shown, Path(base_dir)).build(data, world_path)


_TOP_KEYS = ("spec", "formula", "workspace", "start", "regions", "obstacles", "controller", "simulation")
_TASK_KINDS = ("circle", "converge", "hold")


class _Builder:
    """Schema checks with key paths; one instance per file."""

    def __init__(self, shown: str, base_dir: Path) -> None:
        self.shown = shown
        self.base_dir = base_dir
        self.keys: dict[str, str] = {}  # obstacle name -> its key path (obstacles.O1 or obstacles[0])

    # -- primitives -------------------------------------------------------------------------------

    def fail(self, key: str | None, reason: str) -> WorldError:
        return WorldError(reason, path=self.shown, key=key or None)

    def mapping(self, value: Any, key: str, allowed: Sequence[str]) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping with keys {', '.join(allowed)}, got {_show(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.fail(key, f"keys must be strings, got {_show(k)}")
            if k not in allowed:
                raise self.fail(_join(key, k), _unknown(k, allowed))
        return value

    def number(self, value: Any, key: str, *, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(value, str):
            # PyYAML (YAML 1.1) reads 1e-9 without a dot as a string; accept it as a number.
            if _NUMERIC.fullmatch(value):
                value = float(value)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            kind = "a positive number" if positive else "a non-negative number" if nonneg else "a number"
            raise self.fail(key, f"expected {kind}, got {_show(value)}")
        v = float(value)
        if positive and not v > 0.0:
            raise self.fail(key, f"expected a positive number, got {_show(value)}")
        if nonneg and v < 0.0:
            raise self.fail(key, f"expected a non-negative number, got {_show(value)}")
        return v

    def integer(self, value: Any, key: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
            if isinstance(value, float) and value.is_integer() and value > 0:
                return int(value)
            raise self.fail(key, f"expected a positive integer, got {_show(value)}")
        return value

    def vector(self, value: Any, key: str, n: int | None) -> tuple[float, ...]:
        if not isinstance(value, list | tuple):
            raise self.fail(key, f"expected a list of numbers, got {_show(value)}")
        vec = tuple(self.number(v, f"{key}[{i}]") for i, v in enumerate(value))
        if n is None:
            if len(vec) < 2:
                raise self.fail(key, f"expected at least 2 coordinates (n ≥ 2), got {len(vec)}")
        elif len(vec) != n:
            raise self.fail(key, f"expected {n} coordinates (the dimension of start), got {len(vec)}")
        return vec

    def name(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or not _NAME.match(value):
            raise self.fail(key, f"{_show(value)} is not a valid name ([A-Za-z_][A-Za-z0-9_]*)")
        if value in MITL_KEYWORDS:
            raise self.fail(key, f"{value!r} is an MITL keyword and cannot name a region or obstacle")
        return value

    # -- sections ---------------------------------------------------------------------------------

    def build(self, data: Any, world_path: Path | None) -> World:
        if data is None:
            raise self.fail(None, "the world file is empty")
        top = self.mapping(data, "", _TOP_KEYS)
        for required in ("workspace", "start"):
            if required not in top:
                raise self.fail(required, "missing (required)")
        formula_text, spec_name = self.spec(top)
        ws = self.mapping(top["workspace"], "workspace", ("radius",))
        if "radius" not in ws:
            raise self.fail("workspace.radius", "missing (required)")
        r_w = self.number(ws["radius"], "workspace.radius", positive=True)
        start = self.vector(top["start"], "start", None)
        n = len(start)

        regions = self.regions(top.get("regions"), n)
        obstacles = self.obstacles(top.get("obstacles"), n)
        seen: dict[str, str] = {}
        for section, names in (("regions", regions), ("obstacles", obstacles)):
            for nm in names:
                if nm in seen:
                    key = (
                        self.keys.get(nm, f"{section}.{nm}") if section == "obstacles" else f"{section}.{nm}"
                    )
                    raise self.fail(key, f"name {nm!r} is already used in {seen[nm]} (names must be unique)")
                seen[nm] = section
        controller = self.controller(top.get("controller"), regions)
        simulation = self.simulation(top.get("simulation"))
        world = World(
            workspace_radius=r_w,
            start=start,
            regions=regions,
            obstacles=obstacles,
            controller=controller,
            simulation=simulation,
            formula_text=formula_text,
            spec_name=spec_name,
            path=world_path,
        )
        self.geometry(world)
        return world

    def spec(self, top: dict[str, Any]) -> tuple[str, str]:
        if "spec" in top and "formula" in top:
            raise self.fail("formula", "give either spec (a .mitl file) or formula (inline text), not both")
        if "formula" in top:
            text = top["formula"]
            if not isinstance(text, str) or not text.strip():
                raise self.fail("formula", f"expected the text of a formula, got {_show(text)}")
            return text, f"{self.shown}:formula"
        if "spec" not in top:
            raise self.fail("spec", "missing: give spec (a .mitl file) or formula (inline text)")
        rel = top["spec"]
        if not isinstance(rel, str) or not rel.strip():
            raise self.fail("spec", f"expected a path to a .mitl file, got {_show(rel)}")
        resolved = Path(rel) if Path(rel).is_absolute() else self.base_dir / rel
        try:
            text = resolved.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise self.fail("spec", f"spec file {str(resolved)!r} not found") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise self.fail("spec", f"cannot read spec file {str(resolved)!r}: {exc}") from None
        return text, _display_path(resolved)

    def regions(self, value: Any, n: int) -> dict[str, Region]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail("regions", f"expected a mapping of names to regions, got {_show(value)}")
        out: dict[str, Region] = {}
        for nm, spec in value.items():
            key = f"regions.{nm}"
            self.name(nm, key)
            body = self.mapping(spec, key, ("center", "radius", "task"))
            ball = self.ball(body, key, n)
            task = self.task(body.get("task"), f"{key}.task")
            out[nm] = Region(nm, ball, task)
        return out

    def ball(self, body: dict[str, Any], key: str, n: int) -> Ball:
        for required in ("center", "radius"):
            if required not in body:
                raise self.fail(f"{key}.{required}", "missing (required)")
        centre = self.vector(body["center"], f"{key}.center", n)
        radius = self.number(body["radius"], f"{key}.radius", positive=True)
        return Ball(centre, radius)

    def task(self, value: Any, key: str) -> Task | None:
        if value is None:
            return None
        if isinstance(value, str):
            if value not in _TASK_KINDS:
                raise self.fail(key, _unknown(value, _TASK_KINDS, what="task"))
            value = {value: {}}
        if not isinstance(value, dict) or len(value) != 1:
            raise self.fail(key, f"expected one of {', '.join(_TASK_KINDS)} (a name or a one-key mapping)")
        (kind, params), *_ = value.items()
        if kind not in _TASK_KINDS:
            raise self.fail(_join(key, str(kind)), _unknown(str(kind), _TASK_KINDS, what="task"))
        pkey = f"{key}.{kind}"
        params = {} if params is None else params
        if kind == "circle":
            body = self.mapping(params, pkey, ("speed", "direction"))
            speed = self.number(body.get("speed", Circle().speed), f"{pkey}.speed", positive=True)
            direction = body.get("direction", Circle().direction)
            if direction not in ("clockwise", "counterclockwise"):
                raise self.fail(
                    f"{pkey}.direction", f"expected clockwise or counterclockwise, got {_show(direction)}"
                )
            return Circle(speed, direction)
        if kind == "converge":
            body = self.mapping(params, pkey, ("gain",))
            return Converge(self.number(body.get("gain", Converge().gain), f"{pkey}.gain", positive=True))
        self.mapping(params, pkey, ())
        return Hold()

    def obstacles(self, value: Any, n: int) -> dict[str, Obstacle]:
        if value is None:
            return {}
        if isinstance(value, list):
            named = {f"O{i + 1}": (spec, f"obstacles[{i}]") for i, spec in enumerate(value)}
        elif isinstance(value, dict):
            named = {nm: (spec, f"obstacles.{nm}") for nm, spec in value.items()}
            for nm in value:
                self.name(nm, f"obstacles.{nm}")
        else:
            raise self.fail("obstacles", f"expected a mapping or a list of obstacles, got {_show(value)}")
        out: dict[str, Obstacle] = {}
        for nm, (spec, key) in named.items():
            self.keys[nm] = key
            body = self.mapping(spec, key, ("center", "radius"))
            out[nm] = Obstacle(nm, self.ball(body, key, n))
        return out

    def controller(self, value: Any, regions: dict[str, Region]) -> ControllerOptions:
        if value is None:
            return ControllerOptions()
        body = self.mapping(value, "controller", ("k", "delta", "margin", "phases", "band"))
        k = self.number(body.get("k", ControllerOptions().k), "controller.k", positive=True)
        delta_raw = body.get("delta", "auto")
        if delta_raw == "auto" or delta_raw is None:
            delta = None
        else:
            try:
                delta = self.number(delta_raw, "controller.delta", positive=True)
            except WorldError:
                raise self.fail(
                    "controller.delta", f"expected a positive number or auto, got {_show(delta_raw)}"
                ) from None
        margin = self.number(body.get("margin", ControllerOptions().margin), "controller.margin", nonneg=True)
        if margin >= 1.0:
            raise self.fail("controller.margin", f"expected a number in [0, 1), got {_show(margin)}")
        band = body.get("band", ControllerOptions().band)
        if not isinstance(band, bool):
            raise self.fail("controller.band", f"expected true or false, got {_show(band)}")
        phases: dict[str, Phase] = {}
        raw = body.get("phases") or {}
        if not isinstance(raw, dict):
            raise self.fail("controller.phases", f"expected a mapping of region names, got {_show(raw)}")
        for nm, spec in raw.items():
            key = f"controller.phases.{nm}"
            if nm not in regions:
                raise self.fail(key, _unknown(str(nm), list(regions), what="region"))
            ph = self.mapping(spec, key, ("rho0", "rho_inf", "l"))
            for required in ("rho0", "rho_inf", "l"):
                if required not in ph:
                    raise self.fail(f"{key}.{required}", "missing (required)")
            rho0 = self.number(ph["rho0"], f"{key}.rho0", positive=True)
            rho_inf = self.number(ph["rho_inf"], f"{key}.rho_inf", nonneg=True)
            lam = self.number(ph["l"], f"{key}.l", positive=True)
            if not rho_inf < rho0:
                raise self.fail(f"{key}.rho_inf", f"expected rho_inf < rho0 = {rho0:g}, got {rho_inf:g}")
            phases[nm] = Phase(rho0, rho_inf, lam)
        return ControllerOptions(k=k, delta=delta, margin=margin, phases=phases, band=band)

    def simulation(self, value: Any) -> SimulationOptions:
        if value is None:
            return SimulationOptions()
        keys = ("rtol", "atol", "max_step", "max_rhs_evaluations", "max_wall_time")
        body = self.mapping(value, "simulation", keys)
        d = SimulationOptions()
        return SimulationOptions(
            rtol=self.number(body.get("rtol", d.rtol), "simulation.rtol", positive=True),
            atol=self.number(body.get("atol", d.atol), "simulation.atol", positive=True),
            max_step=self.number(body.get("max_step", d.max_step), "simulation.max_step", positive=True),
            max_rhs_evaluations=self.integer(
                body.get("max_rhs_evaluations", d.max_rhs_evaluations), "simulation.max_rhs_evaluations"
            ),
            max_wall_time=self.number(
                body.get("max_wall_time", d.max_wall_time), "simulation.max_wall_time", positive=True
            ),
        )

    # -- geometry ---------------------------------------------------------------------------------

    def geometry(self, world: World) -> None:
        r_w = world.workspace_radius
        if not _norm(world.start) < r_w:
            raise self.fail("start", f"{_vec(world.start)} is outside the workspace (radius {r_w:g})")
        for nm, ob in world.obstacles.items():
            key = self._key(world, "obstacles", nm)
            if _dist(world.start, ob.ball.center) <= ob.ball.radius:
                raise self.fail("start", f"{_vec(world.start)} is inside obstacle {nm} (not in free space)")
            if not _norm(ob.ball.center) + ob.ball.radius < r_w:
                raise self.fail(key, f"obstacle {nm} is not inside the workspace (radius {r_w:g})")
        for nm, rg in world.regions.items():
            if not _norm(rg.ball.center) + rg.ball.radius < r_w:
                raise self.fail(f"regions.{nm}", f"region {nm} is not inside the workspace (radius {r_w:g})")
        items = list(world.obstacles.items())
        for i, (na, a) in enumerate(items):
            for nb, b in items[i + 1 :]:
                dist = _dist(a.ball.center, b.ball.center)
                if dist <= a.ball.radius + b.ball.radius:
                    raise self.fail(
                        self._key(world, "obstacles", nb),
                        f"obstacles {na} and {nb} intersect (centre distance {dist:.4g} ≤ "
                        f"{a.ball.radius + b.ball.radius:.4g}); Assumption 2 needs disjoint obstacles",
                    )

    def _key(self, world: World, section: str, name: str) -> str:
        return self.keys.get(name, f"{section}.{name}")


def _join(key: str, sub: str) -> str:
    return f"{key}.{sub}" if key else sub


def _unknown(key: str, allowed: Sequence[str], *, what: str = "key") -> str:
    msg = f"unknown {what} {key!r}"
    close = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.5)
    if close:
        msg += f"; did you mean {close[0]!r}?"
    elif allowed:
        msg += f" (expected one of {', '.join(allowed)})"
    return msg


def _show(value: Any) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, float) and value.is_integer():
        return repr(int(value)) if abs(value) < 1e15 else repr(value)
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _vec(v: Sequence[float]) -> str:
    return "[" + ", ".join(f"{c:g}" for c in v) + "]"


def _display_path(p: Path) -> str:
    """``p`` relative to the cwd when it lies under it, else as resolved."""
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p.resolve())
