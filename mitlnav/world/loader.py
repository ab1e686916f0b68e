"""Loading and validating world files (YAML).

Responsibility: ``YAML text → World``, with every problem reported as a
:class:`~mitlnav.errors.WorldError` naming the file and the key path. The only module that
imports yaml.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import reprlib
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, get_args

import yaml

from mitlnav.errors import FileError, WorldError, caret
from mitlnav.files import SPEC_LIMIT, WORLD_LIMIT, read_text
from mitlnav.mitl.syntax import KEYWORDS as MITL_KEYWORDS
from mitlnav.world.geometry import _dist, _norm, overlapping_pairs
from mitlnav.world.model import (
    DEFAULT_MARGIN,
    MAX_LENGTH,
    MIN_MAX_STEP,
    MIN_RTOL,
    Ball,
    Circle,
    ControllerOptions,
    Converge,
    Direction,
    Disturbance,
    Hold,
    Obstacle,
    Phase,
    PlannerOptions,
    Region,
    Robot,
    SimulationOptions,
    Task,
    TaskKind,
    World,
)

__all__ = ["load_world", "world_from_mapping"]

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_NUMERIC = re.compile(r"\s*[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)(e[-+]?[0-9]+)?\s*", re.IGNORECASE)


#: The deepest nesting of YAML collections a world file may use (a world needs five levels).
MAX_YAML_DEPTH = 64
#: The most YAML nodes a world file may hold, each alias counted as the nodes it repeats.
MAX_YAML_NODES = 1_000_000
#: Integers longer than this are not read as numbers (no float holds them; Python caps int parsing).
_MAX_INT_DIGITS = 400


class _TooLarge(str):
    """The text of an integer too large for a float; the schema check reports it."""


def _check_nodes(root: yaml.Node) -> None:
    """Refuse a composed document nested deeper than :data:`MAX_YAML_DEPTH` or larger than
    :data:`MAX_YAML_NODES` nodes once its aliases are expanded (a billion-laughs file).

    An explicit stack over the node graph, each node visited once (aliases share their node, so the
    expanded size of a node is memoised); an alias that refers to an enclosing node (a cycle) counts once.
    """
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 1, False)]
    while stack:
        node, depth, done = stack.pop()
        key = id(node)
        if done:
            on_path.discard(key)
            total = 1 + sum(size.get(id(k), 1) for k in _children(node))
            size[key] = total
            if total > MAX_YAML_NODES:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"more than {MAX_YAML_NODES:,} values once aliases are expanded; "
                    "a world file that large, or an alias bomb, is refused",
                    node.start_mark,
                )
            continue
        if key in size or key in on_path:
            continue
        if depth > MAX_YAML_DEPTH:
            raise yaml.composer.ComposerError(
                None,
                None,
                f"nesting deeper than {MAX_YAML_DEPTH} levels of lists and mappings",
                node.start_mark,
            )
        on_path.add(key)
        stack.append((node, depth, True))
        stack.extend((k, depth + 1, False) for k in _children(node))


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


class _Checked:
    """Compose the whole document, check its size and depth (:func:`_check_nodes`), then construct it."""

    def get_single_data(self) -> Any:
        node = self.get_single_node()  # type: ignore[attr-defined]
        if node is None:
            return None
        _check_nodes(node)
        return self.construct_document(node)  # type: ignore[attr-defined]


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> Any:
    digits = sum(c.isdigit() for c in str(node.value))
    if digits > _MAX_INT_DIGITS:
        return _TooLarge(node.value)
    return yaml.SafeLoader.construct_yaml_int(loader, node)


_Composer = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # only composes: the nodes carry their marks

if hasattr(yaml, "CSafeLoader"):  # libyaml parses and composes (its own nesting cap is 1000 levels)

    class _Loader(_Checked, yaml.CSafeLoader):  # type: ignore[misc,unused-ignore]
        """libyaml's safe loader, with the size and depth checks; duplicate keys rejected."""

else:  # pragma: no cover - PyYAML without libyaml

    class _Loader(_Checked, yaml.SafeLoader):  # type: ignore[no-redef,misc,unused-ignore]
        """The pure-Python safe loader, with the size and depth checks; duplicate keys rejected."""


def _construct_mapping(loader: Any, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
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
                f"duplicate key {_show(key)}",
                key_node.start_mark,
            )
        seen[key] = key_node
    return loader.construct_mapping(node, deep=deep)  # type: ignore[no-any-return]


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def load_world(path: str | os.PathLike[str]) -> World:
    """Read and validate a world file (docs/design.md §4).

    Raises
    ------
    WorldError
        If the file cannot be read, is not valid YAML (with line and column), or fails the schema
        or the geometric validation (with the key path, e.g. ``regions.A.radius``).
    """
    p = Path(path)
    shown = str(path)
    if not os.path.lexists(p):
        raise WorldError("world file not found", path=shown)
    try:
        text = read_text(p, WORLD_LIMIT, what="world file")
    except FileError as exc:
        raise WorldError(exc.reason, path=shown) from None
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
    except RecursionError:  # pragma: no cover - only the pure-Python composer recurses
        raise WorldError(f"invalid YAML: nested deeper than {MAX_YAML_DEPTH} levels", path=shown) from None
    try:
        return world_from_mapping(data, path=p, base_dir=p.parent)
    except WorldError as exc:
        at = _locate(text, exc.key) if exc.key and exc.path == shown else None
        if at is None:
            raise
        line, col = at
        raise WorldError(
            f"{exc.reason}\n{caret(text, line, col)}", path=f"{shown}:{line}:{col}", key=exc.key
        ) from None


_KEY_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _locate(text: str, key: str) -> tuple[int, int] | None:
    """Line and column (1-based) of ``key`` (a key path such as ``regions.A.radius`` or ``start[1]``)
    in the YAML ``text``: the key's own mark, or the deepest part of the path the file has (the
    mapping that lacks a required key). Composed again only to word an error."""
    try:
        node: yaml.Node | None = yaml.compose(text, Loader=_Composer)
    except yaml.YAMLError:  # pragma: no cover - the text loaded a moment ago
        return None
    mark = None
    for name, index in _KEY_PART.findall(key):
        if isinstance(node, yaml.MappingNode) and name:
            hit = next(
                ((k, v) for k, v in node.value if isinstance(k, yaml.ScalarNode) and k.value == name), None
            )
            if hit is None:
                break
            mark, node = hit[0].start_mark, hit[1]
        elif isinstance(node, yaml.SequenceNode) and index and int(index) < len(node.value):
            node = node.value[int(index)]
            mark = node.start_mark
        else:
            break
    return None if mark is None else (mark.line + 1, mark.column + 1)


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


_FRAME = re.compile(r"/?[A-Za-z0-9_][A-Za-z0-9_/.\-]{0,255}\Z")

_TOP_KEYS = (
    "spec",
    "formula",
    "workspace",
    "start",
    "regions",
    "obstacles",
    "robot",
    "margin",
    "controller",
    "simulation",
    "planner",
    "frame",
)
_ROBOT_KEYS = (
    "radius",
    "max_speed",
    "model",
    "lookahead",
    "max_turn_rate",
    "control_rate",
    "latency",
    "localization_noise",
    "response_time",
    "max_accel",
)
_ROBOT_MODELS = ("single_integrator", "unicycle")
_DISTURBANCE_KEYS = ("bound", "kind", "seed", "direction")
_DISTURBANCE_KINDS = ("random", "constant")
_TASK_KINDS: tuple[TaskKind, ...] = get_args(TaskKind)
_DIRECTIONS: tuple[Direction, ...] = get_args(Direction)


class _Builder:
    """Schema checks with key paths; one instance per file."""

    def __init__(self, shown: str, base_dir: Path) -> None:
        self.shown = shown
        self.base_dir = base_dir
        self.keys: dict[str, str] = {}  # obstacle name -> its key path (obstacles.O1 or obstacles[0])
        self.notes: list[str] = []  # deprecations, reported by the preflight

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
        if isinstance(value, str) and not isinstance(value, _TooLarge):
            # PyYAML (YAML 1.1) reads 1e-9 without a dot as a string; accept it as a number.
            if _NUMERIC.fullmatch(value):
                value = float(value)
        kind = "a positive number" if positive else "a non-negative number" if nonneg else "a number"
        if isinstance(value, _TooLarge) or (
            isinstance(value, int) and not isinstance(value, bool) and abs(value) > sys.float_info.max
        ):
            raise self.fail(
                key, f"{_show(value)} is too large: numbers must be finite floats (|x| < 1.8e308)"
            )
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            if isinstance(value, float) and math.isinf(value):
                raise self.fail(
                    key, f"expected {kind}, got {_show(value)} (numbers must be finite, |x| < 1.8e308)"
                )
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
        formula_text, spec_name, spec_path = self.spec(top)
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
        simulation = self.simulation(top.get("simulation"), n)
        robot = self.robot(top.get("robot"), n)
        margin = self.number(top.get("margin", DEFAULT_MARGIN), "margin", positive=True)
        if margin > MAX_LENGTH:
            raise self.fail("margin", _too_long(margin))
        planner = self.planner(top.get("planner"))
        frame = self.frame(top.get("frame"))
        world = World(
            workspace_radius=r_w,
            start=start,
            regions=regions,
            obstacles=obstacles,
            controller=controller,
            simulation=simulation,
            robot=robot,
            margin=margin,
            planner=planner,
            notes=tuple(self.notes),
            formula_text=formula_text,
            spec_name=spec_name,
            path=world_path,
            spec_path=spec_path,
            frame=frame,
        )
        self.geometry(world)
        return world

    def spec(self, top: dict[str, Any]) -> tuple[str, str, Path | None]:
        if "spec" in top and "formula" in top:
            raise self.fail("formula", "give either spec (a .mitl file) or formula (inline text), not both")
        if "formula" in top:
            text = top["formula"]
            if not isinstance(text, str) or not text.strip():
                raise self.fail("formula", f"expected the text of a formula, got {_show(text)}")
            return text, f"{self.shown}:formula", None
        if "spec" not in top:
            raise self.fail("spec", "missing: give spec (a .mitl file) or formula (inline text)")
        rel = top["spec"]
        if not isinstance(rel, str) or not rel.strip():
            raise self.fail("spec", f"expected a path to a .mitl file, got {_show(rel)}")
        resolved = Path(rel) if Path(rel).is_absolute() else self.base_dir / rel
        if not os.path.lexists(resolved):
            raise self.fail("spec", f"spec file {_show(str(resolved))} not found")
        try:
            text = read_text(resolved, SPEC_LIMIT)
        except FileError as exc:
            raise self.fail("spec", str(exc)) from None
        return text, _display_path(resolved), resolved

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
            if direction not in _DIRECTIONS:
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
        if delta is not None and delta > MAX_LENGTH:
            raise self.fail("controller.delta", _too_long(delta))
        if "margin" in body:
            # The relative entry margin of earlier versions: the world-level margin (metres) replaced it.
            self.number(body["margin"], "controller.margin", nonneg=True)
            self.notes.append(
                "controller.margin is deprecated and ignored: the world-level margin (metres, default "
                f"{DEFAULT_MARGIN:g}) sets the robustness every plan guarantees"
            )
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
        return ControllerOptions(k=k, delta=delta, phases=phases, band=band)

    def simulation(self, value: Any, n: int) -> SimulationOptions:
        if value is None:
            return SimulationOptions()
        keys = ("rtol", "atol", "max_step", "max_rhs_evaluations", "max_wall_time", "disturbance")
        body = self.mapping(value, "simulation", keys)
        d = SimulationOptions()
        rtol = self.number(body.get("rtol", d.rtol), "simulation.rtol", positive=True)
        if rtol < MIN_RTOL:
            raise self.fail(
                "simulation.rtol", f"{rtol:g} is below the floor of {MIN_RTOL:g} (RK45 cannot go finer)"
            )
        max_step = self.number(body.get("max_step", d.max_step), "simulation.max_step", positive=True)
        if max_step < MIN_MAX_STEP:
            raise self.fail(
                "simulation.max_step",
                f"{max_step:g} s is below the floor of {MIN_MAX_STEP:g} s (a second of motion would be a "
                "million steps)",
            )
        return SimulationOptions(
            rtol=rtol,
            atol=self.number(body.get("atol", d.atol), "simulation.atol", positive=True),
            max_step=max_step,
            max_rhs_evaluations=self.integer(
                body.get("max_rhs_evaluations", d.max_rhs_evaluations), "simulation.max_rhs_evaluations"
            ),
            max_wall_time=self.number(
                body.get("max_wall_time", d.max_wall_time), "simulation.max_wall_time", positive=True
            ),
            disturbance=self.disturbance(body.get("disturbance"), n),
        )

    def disturbance(self, value: Any, n: int) -> Disturbance | None:
        if value is None:
            return None
        key = "simulation.disturbance"
        body = self.mapping(value, key, _DISTURBANCE_KEYS)
        if "bound" not in body:
            raise self.fail(f"{key}.bound", "missing (required): the largest ‖w(t)‖, in m/s")
        bound = self.number(body["bound"], f"{key}.bound", nonneg=True)
        kind = body.get("kind", "random")
        if kind not in _DISTURBANCE_KINDS:
            raise self.fail(f"{key}.kind", _unknown(str(kind), _DISTURBANCE_KINDS, what="disturbance kind"))
        seed = body.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise self.fail(f"{key}.seed", f"expected a non-negative integer, got {_show(seed)}")
        direction = None
        if "direction" in body:
            if kind != "constant":
                raise self.fail(f"{key}.direction", "a direction applies to kind: constant only")
            direction = self.vector(body["direction"], f"{key}.direction", n)
            length = _norm(direction)
            if not length > 0.0:
                raise self.fail(f"{key}.direction", "expected a non-zero vector")
            direction = tuple(c / length for c in direction)
        return Disturbance(bound, "constant" if kind == "constant" else "random", seed, direction)

    def robot(self, value: Any, n: int) -> Robot:
        if value is None:
            return Robot()
        body = self.mapping(value, "robot", _ROBOT_KEYS)
        d = Robot()
        radius = self.number(body.get("radius", d.radius), "robot.radius", nonneg=True)
        if radius > MAX_LENGTH:
            raise self.fail("robot.radius", _too_long(radius))
        max_speed = d.max_speed  # a documented default unless the world says otherwise (null: none)
        if "max_speed" in body:
            value = body["max_speed"]
            max_speed = None if value is None else self.number(value, "robot.max_speed", positive=True)
        model = body.get("model", d.model)
        if model not in _ROBOT_MODELS:
            raise self.fail("robot.model", _unknown(str(model), _ROBOT_MODELS, what="robot model"))
        unicycle = model == "unicycle"
        if unicycle and n != 2:
            raise self.fail("robot.model", f"a unicycle needs a 2-D world (start has {n} coordinates)")
        for only in ("lookahead", "max_turn_rate"):
            if only in body and not unicycle:
                raise self.fail(f"robot.{only}", f"{only} applies to model: unicycle only")
        lookahead = self.number(body.get("lookahead", d.lookahead), "robot.lookahead", positive=True)
        turn = None
        if body.get("max_turn_rate") is not None:
            turn = self.number(body["max_turn_rate"], "robot.max_turn_rate", positive=True)
        rate = None
        if body.get("control_rate") is not None:
            rate = self.number(body["control_rate"], "robot.control_rate", positive=True)
        loop = {
            k: self.number(body.get(k, 0.0), f"robot.{k}", nonneg=True)
            for k in ("latency", "localization_noise", "response_time")
        }
        accel = None
        if body.get("max_accel") is not None:
            accel = self.number(body["max_accel"], "robot.max_accel", positive=True)
        if rate is None:
            for k in ("latency", "localization_noise", "response_time", "max_accel"):
                if body.get(k) not in (None, 0, 0.0):
                    raise self.fail(
                        f"robot.{k}",
                        f"{k} describes a sampled control loop: give robot.control_rate (Hz) too, or leave it out "
                        "for the continuous-time reference",
                    )
        elif max_speed is None:
            raise self.fail(
                "robot.max_speed",
                "a sampled control loop (robot.control_rate) needs a speed limit: a command held for a period "
                "must be bounded to bound where it carries the robot; give robot.max_speed (m/s)",
            )
        return Robot(
            radius,
            max_speed,
            "unicycle" if unicycle else "single_integrator",
            lookahead,
            turn,
            rate,
            loop["latency"],
            loop["localization_noise"],
            loop["response_time"],
            accel,
        )

    def planner(self, value: Any) -> PlannerOptions:
        if value is None:
            return PlannerOptions()
        body = self.mapping(value, "planner", ("hold_window",))
        hold = body.get("hold_window", PlannerOptions().hold_window)
        if hold not in ("exact", "paper"):
            raise self.fail(
                "planner.hold_window",
                f"expected exact (entry by b) or paper (entry by b − h, eq. 33), got {_show(hold)}",
            )
        return PlannerOptions(hold_window=hold)

    def frame(self, value: Any) -> str | None:
        """``frame:``, the coordinate frame a robot's log must give its poses in (docs/logs.md)."""
        if value is None:
            return None
        if not isinstance(value, str) or not _FRAME.match(value):
            raise self.fail(
                "frame",
                f"expected the name of a coordinate frame (letters, digits, _ and /, e.g. map), got {_show(value)}",
            )
        return value.lstrip("/")

    # -- geometry ---------------------------------------------------------------------------------

    def geometry(self, world: World) -> None:
        r_w = world.workspace_radius
        if r_w > MAX_LENGTH:
            raise self.fail("workspace.radius", _too_long(r_w))
        for section, named in (("regions", world.regions), ("obstacles", world.obstacles)):
            for nm, item in named.items():
                key = self._key(world, section, nm)
                if item.ball.radius > MAX_LENGTH:
                    raise self.fail(f"{key}.radius", _too_long(item.ball.radius))
                if max(map(abs, item.ball.center)) > MAX_LENGTH:
                    raise self.fail(f"{key}.center", _too_long(max(map(abs, item.ball.center))))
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
        pairs = overlapping_pairs([o.ball for _, o in items])
        if pairs:
            (na, a), (nb, b) = items[pairs[0][0]], items[pairs[0][1]]
            dist = _dist(a.ball.center, b.ball.center)
            raise self.fail(
                self._key(world, "obstacles", nb),
                f"obstacles {na} and {nb} intersect (centre distance {dist:.4g} ≤ "
                f"{a.ball.radius + b.ball.radius:.4g}); Assumption 2 needs disjoint obstacles",
            )

    def _key(self, world: World, section: str, name: str) -> str:
        return self.keys.get(name, f"{section}.{name}")


def _too_long(v: float) -> str:
    return f"{v:g} m is beyond the largest supported length, {MAX_LENGTH:g} m (squared distances must stay finite)"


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


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxtuple, _SHORT.maxdict = 2, 4, 4, 3
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 50, 50, 40


def _show(value: Any) -> str:
    """A short, bounded rendering of a YAML value for a message (never the whole of a large value)."""
    if value is None:
        return "nothing"
    if isinstance(value, _TooLarge):
        digits = sum(c.isdigit() for c in value)
        return f"{value[:12]}… (an integer of {digits} digits)"
    if isinstance(value, bool):
        return repr(value)
    if isinstance(value, int) and value.bit_length() > 160:
        return f"{str(value)[:12]}… (an integer of {len(str(value))} digits)"
    if isinstance(value, float) and value.is_integer():
        return repr(int(value)) if abs(value) < 1e15 else repr(value)
    text = _SHORT.repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _vec(v: Sequence[float]) -> str:
    return "[" + ", ".join(f"{c:g}" for c in v) + "]"


def _display_path(p: Path) -> str:
    """``p`` relative to the cwd when it lies under it, else as resolved."""
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p.resolve())
