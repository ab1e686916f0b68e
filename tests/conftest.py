"""Shared test configuration: Hypothesis profiles (select with HYPOTHESIS_PROFILE=ci|dev|thorough) and the
session fixtures of the paper's Section V (``paper_world``, ``paper_plan``, ``paper_run``): the world, plan and
run are frozen values, so one copy serves every test that only reads them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from mitlnav import api
from mitlnav.check.verdict import Verdict
from mitlnav.control.simulate import Run
from mitlnav.world.model import World

SPECS = Path(__file__).resolve().parent.parent / "specs"

settings.register_profile(
    "ci", max_examples=100, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=100, deadline=None)
settings.register_profile("thorough", max_examples=2000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def paper_world() -> World:
    """Section V's world (specs/paper.yaml): formula (37), the ten obstacles of Table I, start [−4, 11]."""
    return api.load_world(SPECS / "paper.yaml")


@pytest.fixture(scope="session")
def paper_plan(paper_world: World) -> api.Plan:
    """The plan of (37) in the paper world (decomposition, schedule, automaton, preflight warnings)."""
    return api.plan(api.spec_of_world(paper_world), paper_world)


@pytest.fixture(scope="session")
def paper_run(paper_world: World, paper_plan: api.Plan) -> tuple[Run, Verdict]:
    """The simulated run of the paper plan and its verdict on the original formula."""
    run = api.run(paper_plan, paper_world)
    return run, api.check(paper_plan.spec, run.trajectory, paper_world)
