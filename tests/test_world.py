"""World files: loading, schema errors with key paths, geometric validation, r̄ (Prop. 5) and preflight."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml
from worlds import RAY_CLEARANCE_DEG, random_sphere_world

from mitlnav.errors import WorldError
from mitlnav.mitl.parser import KEYWORDS
from mitlnav.world.geometry import check_mode_sets, mode_delta, separation
from mitlnav.world.loader import MITL_KEYWORDS, load_world, world_from_mapping
from mitlnav.world.model import Ball, Circle, Converge, Hold, Phase

SPECS = Path(__file__).resolve().parent.parent / "specs"
TABLE_I = [
    ([0, 5], 3),
    ([6, 3], 2),
    ([-6, 3], 2),
    ([0, -7], 3),
    ([6, -5], 2),
    ([-6, -5], 2),
    ([10, 0], 2),
    ([-10, 0], 2),
    ([3, -0.9], 2),
    ([-3, -0.9], 2),
]


def paper() -> dict:
    """A mapping for the paper's world with an inline formula (mutated by the bad-world tests)."""
    return {
        "formula": "F[0, 10] A & G !O1",
        "workspace": {"radius": 15},
        "start": [-4, 11],
        "regions": {
            "A": {"center": [0, 0], "radius": 1, "task": {"circle": {"speed": 2, "direction": "clockwise"}}},
            "B": {"center": [3, 4], "radius": 2, "task": {"converge": {"gain": 0.9428090415820634}}},
        },
        "obstacles": {f"O{i + 1}": {"center": c, "radius": r} for i, (c, r) in enumerate(TABLE_I)},
        "controller": {"k": 1, "delta": "auto"},
    }


# ---------------------------------------------------------------------------------------------------
# happy paths


def test_paper_world_loads_with_its_spec(paper_world) -> None:
    w = paper_world
    assert w.dimension == 2 and w.workspace_radius == 15.0 and w.start == (-4.0, 11.0)
    assert list(w.obstacles) == [f"O{i}" for i in range(1, 11)]
    assert [(list(o.ball.center), o.ball.radius) for o in w.obstacles.values()] == [
        ([float(v) for v in c], float(r)) for c, r in TABLE_I
    ]
    assert w.regions["A"].ball == Ball((0.0, 0.0), 1.0)
    assert w.regions["A"].task == Circle(2.0, "clockwise")
    assert w.regions["B"].task == Converge(0.9428090415820634)
    assert w.controller.k == 1.0 and w.controller.delta is None and w.margin == 0.001
    assert w.controller.phases == {}
    assert "let te = 22" in w.formula_text and "G !O10" in w.formula_text
    assert w.spec_name.endswith("paper.mitl")
    assert w.path is not None and w.path.name == "paper.yaml"


def test_paper_cdc_world_has_the_cdc_phases() -> None:
    w = load_world(SPECS / "paper_cdc.yaml")
    assert w.controller.phases == {"A": Phase(270.0, 1e-9, 0.8), "B": Phase(332.0, 1e-9, 0.35)}
    assert w.obstacles == load_world(SPECS / "paper.yaml").obstacles


def test_paper_start_is_well_away_from_every_ray(paper_world) -> None:
    """docs/paper.md §5: the example's start must not lie near an Mᵢ ray for goal A or B."""
    w = paper_world
    for goal in ("A", "B"):
        g = w.ball(goal).center
        for ob in w.obstacles.values():
            p = ob.ball.center
            q = [s - c for s, c in zip(w.start, p, strict=True)]
            r = [c - d for c, d in zip(p, g, strict=True)]
            cos = sum(a * b for a, b in zip(q, r, strict=True)) / (math.hypot(*q) * math.hypot(*r))
            assert math.degrees(math.acos(min(1.0, cos))) > 30.0


def test_obstacle_list_is_named_in_order_and_inline_formula_is_named() -> None:
    data = paper()
    data["obstacles"] = [{"center": c, "radius": r} for c, r in TABLE_I[:3]]
    w = world_from_mapping(data, path="inline.yaml")
    assert list(w.obstacles) == ["O1", "O2", "O3"]
    assert w.obstacles["O3"].ball == Ball((-6.0, 3.0), 2.0)
    assert w.spec_name == "inline.yaml:formula" and w.formula_text == "F[0, 10] A & G !O1"


def test_task_spellings_and_yaml_quirks(tmp_path: Path) -> None:
    text = """
formula: F[0,5] A
workspace: {radius: 10}
start: [5, 0, 0]
regions:
  A: {center: [0, 0, 0], radius: 1, task: hold}
  B: {center: [0, 4, 0], radius: 1, task: {hold: {}}}
  C: {center: [0, -4, 0], radius: 1}
controller: {delta: 0.1, phases: {A: {rho0: 100, rho_inf: 1e-9, l: 1}}}
simulation: {max_rhs_evaluations: 1000, max_wall_time: 5}
"""
    path = tmp_path / "w.yaml"
    path.write_text(text)
    w = load_world(path)
    assert w.dimension == 3 and w.obstacles == {}
    assert w.regions["A"].task == Hold() and w.regions["B"].task == Hold() and w.regions["C"].task is None
    assert w.controller.delta == 0.1
    assert w.controller.phases["A"].rho_inf == 1e-9  # "1e-9" is a string to YAML 1.1; accepted
    assert w.simulation.max_rhs_evaluations == 1000 and w.simulation.max_wall_time == 5.0


def test_spec_path_is_resolved_relative_to_the_world_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "m.mitl").write_text("F[0,5] A\n")
    path = tmp_path / "w.yaml"
    data = paper()
    del data["formula"]
    data["spec"] = "sub/m.mitl"
    path.write_text(yaml.safe_dump(data))
    w = load_world(path)
    assert w.formula_text == "F[0,5] A\n"
    assert Path(w.spec_name).resolve() == (tmp_path / "sub" / "m.mitl").resolve()


def test_keywords_match_the_parser() -> None:
    assert MITL_KEYWORDS == KEYWORDS


# ---------------------------------------------------------------------------------------------------
# bad worlds: each names the key path


def _set(data: dict, dotted: str, value: object) -> dict:
    node = data
    *head, last = dotted.split(".")
    for k in head:
        node = node[k]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value
    return data


_DELETE = object()

BAD = [
    # (mutation path, value, expected key path, expected words in the reason)
    ("regions.A.radius", -1, "regions.A.radius", "expected a positive number, got -1"),
    ("regions.A.centre", [0, 0], "regions.A.centre", "did you mean 'center'"),
    ("obstacle", {}, "obstacle", "did you mean 'obstacles'"),
    ("obstacles.O1.center", [0, 5, 1], "obstacles.O1.center", "expected 2 coordinates"),
    ("start", [0, 5], "start", "inside obstacle O1"),
    ("start", [15, 0], "start", "outside the workspace"),
    ("start", [1], "start", "at least 2 coordinates"),
    ("regions.B.center", [14, 0], "regions.B", "not inside the workspace"),
    ("obstacles.O2.center", [3, 3], "obstacles.O2", "intersect"),
    ("obstacles.A", {"center": [12, 5], "radius": 0.5}, "obstacles.A", "already used"),
    ("regions.F", {"center": [12, 5], "radius": 0.5}, "regions.F", "keyword"),
    ("regions.1A", {"center": [12, 5], "radius": 0.5}, "regions.1A", "not a valid name"),
    ("controller.phases", {"C": {"rho0": 1, "rho_inf": 0, "l": 1}}, "controller.phases.C", "unknown region"),
    ("controller.phases", {"A": {"rho0": 1, "rho_inf": 0}}, "controller.phases.A.l", "missing"),
    ("controller.delta", -0.1, "controller.delta", "positive number"),
    ("controller.delta", "big", "controller.delta", "positive number or auto"),
    ("margin", -0.5, "margin", "positive number"),
    ("controller.gain", 1, "controller.gain", "unknown key"),
    ("regions.A.task", {"spin": {}}, "regions.A.task.spin", "unknown task"),
    ("regions.A.task", {"circle": {"direction": "cw"}}, "regions.A.task.circle.direction", "clockwise"),
    ("regions.B.task", {"converge": {"gian": 1}}, "regions.B.task.converge.gian", "did you mean 'gain'"),
    ("workspace", _DELETE, "workspace", "missing"),
    ("workspace.radius", "wide", "workspace.radius", "positive number"),
    ("spec", "x.mitl", "formula", "not both"),
    ("simulation", {"rtol": 1e-8, "max_stepp": 1}, "simulation.max_stepp", "did you mean 'max_step'"),
    ("simulation", {"max_rhs_evaluations": 0}, "simulation.max_rhs_evaluations", "positive integer"),
    ("regions.A.radius", True, "regions.A.radius", "positive number"),
]


@pytest.mark.parametrize(("where", "value", "key", "words"), BAD, ids=[f"{b[0]}={b[1]!r}" for b in BAD])
def test_bad_world_names_the_key_path(where: str, value: object, key: str, words: str) -> None:
    data = _set(paper(), where, value)
    with pytest.raises(WorldError) as info:
        world_from_mapping(data, path="bad.yaml")
    err = info.value
    assert err.key == key and err.path == "bad.yaml"
    assert str(err).startswith(f"bad.yaml: {key}: ")
    assert words in err.reason


def test_bad_obstacle_in_a_list_names_its_index() -> None:
    data = paper()
    data["obstacles"] = [{"center": [0, 5], "radius": 3}, {"center": [6, 3], "radius": 0}]
    with pytest.raises(WorldError, match=r"obstacles\[1\]\.radius: expected a positive number, got 0"):
        world_from_mapping(data, path="bad.yaml")


def test_missing_spec_file_is_named(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    data = paper()
    del data["formula"]
    data["spec"] = "nowhere.mitl"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError) as info:
        load_world(path)
    assert (
        info.value.key == "spec" and "nowhere.mitl" in info.value.reason and "not found" in info.value.reason
    )


def test_yaml_syntax_error_has_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    path.write_text("formula: F[0,5] A\nworkspace: {radius: 10\nstart: [1, 1]\n")
    with pytest.raises(WorldError) as info:
        load_world(path)
    text = str(info.value)
    assert str(path) in text and "line 3, column" in text and "^" in text
    assert "Traceback" not in text


def test_duplicate_yaml_key_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    path.write_text("formula: F[0,5] A\nworkspace: {radius: 10}\nstart: [1, 1]\nstart: [2, 2]\n")
    with pytest.raises(WorldError, match=r"line 4, column 1: duplicate key 'start'"):
        load_world(path)


def test_missing_world_file_and_empty_file(tmp_path: Path) -> None:
    with pytest.raises(WorldError, match="not found"):
        load_world(tmp_path / "none.yaml")
    (tmp_path / "e.yaml").write_text("# nothing\n")
    with pytest.raises(WorldError, match="empty"):
        load_world(tmp_path / "e.yaml")


# ---------------------------------------------------------------------------------------------------
# r̄ and preflight


def test_separation_of_table_i(paper_world) -> None:
    """docs/paper.md §1: r̄ = (√24.21 − 4)/2 = 0.460183, binding O2–O9 (mirror O3–O10)."""
    w = paper_world
    sep = separation({n: o.ball for n, o in w.obstacles.items()}, w.workspace_radius)
    assert sep.r_bar == pytest.approx((math.sqrt(24.21) - 4.0) / 2.0, abs=1e-12)
    assert round(sep.r_bar, 6) == 0.460183
    assert sep.binding in {("O2", "O9"), ("O3", "O10")}


def test_separation_boundary_binding_and_overlap() -> None:
    sep = separation({"a": Ball((8.0, 0.0), 1.0), "b": Ball((-5.0, 0.0), 1.0)}, 10.0)
    assert sep.r_bar == pytest.approx(0.5) and sep.binding == ("a",)
    sep = separation({"a": Ball((0.0, 0.0), 2.0), "b": Ball((3.0, 0.0), 2.0)}, 10.0)
    assert sep.r_bar == pytest.approx(-0.5) and sep.binding == ("a", "b")
    assert separation({}, 10.0).r_bar == math.inf


def test_paper_delta_10_warns_with_the_binding_pair(paper_world) -> None:
    w = paper_world
    w10 = dataclasses.replace(w, controller=dataclasses.replace(w.controller, delta=10.0))
    warnings = check_mode_sets(w10, list(w.obstacles), "A")
    assert any("δ = 10 ≥ r̄ = 0.4602 (binding pair O2–O9)" in m for m in warnings), warnings
    assert any("δ-shell" in m and "O9" in m for m in warnings)


def test_paper_precedence_mode_warns_that_b_overlaps_o1_and_o2(paper_world) -> None:
    w = paper_world
    warnings = check_mode_sets(w, [*w.obstacles, "B"], "A")
    overlaps = [m for m in warnings if "overlap" in m]
    assert any("O1 and B" in m for m in overlaps) and any("O2 and B" in m for m in overlaps)
    goal_b = check_mode_sets(w, list(w.obstacles), "B")
    assert any("goal region B overlaps" in m and "O1" in m and "O2" in m for m in goal_b)


def test_auto_delta_is_inside_r_bar_and_keeps_goal_centres_out_of_shells(paper_world) -> None:
    w = paper_world
    obstacles = list(w.obstacles)
    assert mode_delta(w, obstacles, "A") == pytest.approx(0.9 * 0.4601829200285086)
    # x_b = [3, 4] is √10 − 3 = 0.1623 from O1's surface (docs/paper.md §1)
    assert mode_delta(w, obstacles, "B") == pytest.approx(0.9 * (math.sqrt(10.0) - 3.0))
    assert check_mode_sets(w, obstacles, "A") == []
    assert not any("δ" in m for m in check_mode_sets(w, obstacles, "B"))


def test_unknown_mode_set_is_a_key_error(paper_world) -> None:
    w = paper_world
    with pytest.raises(KeyError, match="O11"):
        check_mode_sets(w, ["O11"], "A")


@pytest.mark.parametrize("seed", range(40))
@pytest.mark.parametrize("n", [2, 3, 5])
def test_random_worlds_satisfy_the_papers_assumptions(seed: int, n: int) -> None:
    """tests/worlds.py: Assumption 2 with margin, B separated (Prop. 5 in the precedence mode), no warnings."""
    w = random_sphere_world(seed, n=n, n_obstacles=5)
    assert w.dimension == n and len(w.obstacles) == 5
    obstacles = list(w.obstacles)
    for avoided in (obstacles, [*obstacles, "B"], [*obstacles, "A", "B"]):
        sep = separation({k: w.ball(k) for k in avoided}, w.workspace_radius)
        assert sep.r_bar >= 0.4 - 1e-12
    assert check_mode_sets(w, [*obstacles, "B"], "A") == []
    assert check_mode_sets(w, obstacles, "B") == []
    assert min(math.dist(w.start, w.ball(k).center) - w.ball(k).radius for k in w.names) >= 0.8 - 1e-12
    assert RAY_CLEARANCE_DEG >= 10.0
    # a reproducible generator
    assert random_sphere_world(seed, n=n, n_obstacles=5) == w


@pytest.mark.parametrize(
    "body, where, key",
    [
        ("  A: {center: [4, 2], radius: -1}\n", ":5:23", "regions.A.radius"),
        ("  A: {centre: [4, 2], radius: 1}\n", ":5:7", "regions.A.centre"),
        ("  A:\n    center: [4, 2]\n    radius: [1]\n", ":7:5", "regions.A.radius"),
        ("  A: {radius: 1}\n", ":5:3", "regions.A.center"),  # missing: the mapping that lacks it
    ],
)
def test_world_errors_name_the_line_and_column_of_the_key(tmp_path, body, where, key):
    """docs/worlds.md: ``FILE:LINE:COL: key.path: reason`` and the line with a caret under the key."""
    w = tmp_path / "w.yaml"
    w.write_text('formula: "F[0, 5] A"\nworkspace: {radius: 10}\nstart: [1, 1]\nregions:\n' + body)
    with pytest.raises(WorldError) as e:
        load_world(w)
    text = str(e.value)
    assert text.startswith(f"{w}{where}: {key}: "), text
    line, col = (int(v) for v in where.strip(":").split(":"))
    shown, mark = text.splitlines()[-2:]
    assert shown.strip() == body.splitlines()[line - 5].strip()
    assert mark.index("^") - (len(shown) - len(shown.lstrip())) == col - 1 - (
        len(body.splitlines()[line - 5]) - len(body.splitlines()[line - 5].lstrip())
    )
