"""Real robots (issue 8): the world's robot, margin and disturbance sections, and the simulator's start state."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from mitlnav import api
from mitlnav.control.simulate import simulate
from mitlnav.errors import WorldError
from mitlnav.world.loader import world_from_mapping
from mitlnav.world.model import DEFAULT_MARGIN, Disturbance, Robot

SPECS = Path(__file__).resolve().parent.parent / "specs"


def paper_data() -> dict:
    return yaml.safe_load((SPECS / "paper.yaml").read_text())


def load(data: dict):
    return world_from_mapping(data, path=SPECS / "paper.yaml", base_dir=SPECS)


def with_(data: dict, **top) -> dict:
    out = copy.deepcopy(data)
    out.update(top)
    return out


# ---------------------------------------------------------------------------------------------------
# the world contract


def test_defaults_are_a_point_robot_with_a_small_nonzero_margin() -> None:
    w = load(paper_data())
    assert w.robot == Robot() and w.robot.radius == 0.0 and w.robot.max_speed is None
    assert w.robot.model == "single_integrator" and not w.robot.is_unicycle
    assert w.margin == DEFAULT_MARGIN > 0.0
    assert w.simulation.disturbance is None


def test_robot_margin_and_disturbance_load() -> None:
    data = with_(
        paper_data(),
        robot={"radius": 0.2, "max_speed": 4, "model": "unicycle", "lookahead": 0.05, "max_turn_rate": 6},
        margin=0.02,
    )
    data["simulation"] = {"disturbance": {"bound": 0.2, "kind": "constant", "direction": [3, 4]}}
    w = load(data)
    assert w.robot == Robot(0.2, 4.0, "unicycle", 0.05, 6.0) and w.robot.is_unicycle
    assert w.margin == 0.02
    assert w.simulation.disturbance == Disturbance(0.2, "constant", 0, (0.6, 0.8))


BAD = [
    ({"robot": {"radius": -1}}, "robot.radius", "non-negative"),
    ({"robot": {"raduis": 1}}, "robot.raduis", "did you mean 'radius'"),
    ({"robot": {"model": "unicyle"}}, "robot.model", "did you mean 'unicycle'"),
    ({"robot": {"max_speed": 0}}, "robot.max_speed", "positive"),
    ({"robot": {"lookahead": 0.1}}, "robot.lookahead", "unicycle only"),
    ({"robot": {"model": "unicycle", "lookahead": 0}}, "robot.lookahead", "positive"),
    ({"margin": 0}, "margin", "positive"),
    ({"margni": 0.1}, "margni", "did you mean 'margin'"),
    ({"simulation": {"disturbance": {"kind": "random"}}}, "simulation.disturbance.bound", "missing"),
    ({"simulation": {"disturbance": {"bound": 1, "kind": "gust"}}}, "simulation.disturbance.kind", "gust"),
    ({"simulation": {"disturbance": {"bound": 1, "seed": -2}}}, "simulation.disturbance.seed", "integer"),
    (
        {"simulation": {"disturbance": {"bound": 1, "direction": [1, 0]}}},
        "simulation.disturbance.direction",
        "constant only",
    ),
    (
        {"simulation": {"disturbance": {"bound": 1, "kind": "constant", "direction": [0, 0]}}},
        "simulation.disturbance.direction",
        "non-zero",
    ),
]


@pytest.mark.parametrize(("top", "key", "words"), BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_bad_robot_sections_name_the_key_path(top: dict, key: str, words: str) -> None:
    with pytest.raises(WorldError) as info:
        load(with_(paper_data(), **top))
    assert info.value.key == key
    assert words in info.value.reason


def test_a_unicycle_needs_a_planar_world() -> None:
    data = yaml.safe_load((SPECS / "space.yaml").read_text())
    data["robot"] = {"model": "unicycle"}
    with pytest.raises(WorldError) as info:
        world_from_mapping(data, path=SPECS / "space.yaml", base_dir=SPECS)
    assert info.value.key == "robot.model" and "2-D" in info.value.reason


@pytest.mark.parametrize("path", sorted(SPECS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_example_world_still_loads(path: Path) -> None:
    assert api.load_world(path).margin > 0


# ---------------------------------------------------------------------------------------------------
# the simulator's start state and its idle modes


def test_explicit_start_state_equals_the_world_start() -> None:
    w = api.load_world(SPECS / "paper.yaml")
    p = api.plan(api.spec_of_world(w), w)
    a = simulate(p.automaton, w, t_final=28.0)
    b = simulate(p.automaton, w, x0=np.array(w.start), t_final=28.0)
    assert np.array_equal(a.trajectory.x, b.trajectory.x) and a.events == b.events
    c = simulate(p.automaton, w, x0=[-4.0, 10.5], t_final=28.0)
    assert c.trajectory.x[0].tolist() == [-4.0, 10.5] and c.outcome == "done"


def test_idle_modes_hold_position_with_two_samples_whatever_the_horizon() -> None:
    w = api.load_world(SPECS / "paper.yaml")
    p = api.plan(api.spec_of_world(w), w)
    r = simulate(p.automaton, w, t_final=1e7)
    done = [i for i, m in enumerate(r.trajectory.mode) if m == "done"]
    assert len(done) == 2 and r.trajectory.t[-1] == 1e7
    assert np.array_equal(r.trajectory.x[done[0]], r.trajectory.x[done[1]])
