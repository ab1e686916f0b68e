"""A fast subset of the planner study (benchmarks/bench_planner.py): one mission of every family."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_planner.py"
_spec = importlib.util.spec_from_file_location("bench_planner", _PATH)
assert _spec is not None and _spec.loader is not None
study = importlib.util.module_from_spec(_spec)
sys.modules["bench_planner"] = study  # dataclasses look their module up there
_spec.loader.exec_module(study)

MISSIONS = study.missions(len(study.FAMILIES), seed=7)  # every family once, in 2-D


@pytest.mark.parametrize("mission", MISSIONS, ids=[m.family for m in MISSIONS])
def test_feasible_missions_are_satisfied_and_infeasible_ones_refused(mission):
    out = study.fly(mission)
    assert out.ok, (out.status, out.detail, mission.formula, mission.world)
    if mission.feasible:
        assert out.robustness >= study.MARGIN
    else:
        assert out.detail  # refused with a reason, before any run


def test_the_study_covers_2d_and_3d_worlds():
    dims = {m.dim for m in study.missions(2 * len(study.FAMILIES), seed=0)}
    assert dims == {2, 3}


def _new_family_missions() -> list:
    """A seeded few of the families of issue 19: repeated regions (feasible and not) and patrol tours."""
    out = []
    names = ["repeated regions", "infeasible: repeated regions", "patrol tour at max_speed"]
    for i, family in enumerate(names * 2):
        rng = study.random.Random(1_900 + i)
        w = study.random_world(rng, 2 if i < len(names) else 3)
        formula, feasible = study.FAMILIES[family](rng, w)
        out.append(
            study.Mission(
                family, 2 if i < len(names) else 3, 1_900 + i, {**w, "formula": formula}, formula, feasible
            )
        )
    return out


NEW = _new_family_missions()


@pytest.mark.parametrize("mission", NEW, ids=[f"{m.family}-{m.dim}d" for m in NEW])
def test_repeated_regions_and_patrol_tours(mission):
    out = study.fly(mission)
    assert out.ok, (out.status, out.detail, mission.formula, mission.world)


@pytest.mark.parametrize("mission", [m for m in NEW if m.feasible], ids=lambda m: f"{m.family}-{m.dim}d")
def test_no_reach_mode_is_entered_after_its_deadline(mission):
    """Each visit's reach begins by its deadline (so a run does not depend on a guard that already
    holds when a mode is entered late: such a mode is a violation, issue 19 item 3)."""
    from mitlnav import api
    from mitlnav.world.loader import world_from_mapping

    world = world_from_mapping(mission.world)
    p = api.plan(api.parse_spec(mission.formula), world)
    r = api.run(p, world)
    assert r.outcome == "done", r.reason
    for m in r.modes:
        mode = p.automaton.by_name.get(m.name)
        if mode is not None and mode.kind == "reach" and mode.flow.deadline is not None:
            assert m.start <= mode.flow.deadline.resolve(r.events) + 1e-9, (
                m.name,
                m.start,
                mode.flow.deadline,
            )
