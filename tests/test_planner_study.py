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
