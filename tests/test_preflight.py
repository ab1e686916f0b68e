"""Preflight (plan/preflight.py): where the paper's guarantees do not hold, before anything runs."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from mitlnav import api
from mitlnav.plan.preflight import preflight
from mitlnav.world.loader import world_from_mapping

SPECS = Path(__file__).resolve().parent.parent / "specs"


def _paper(**changes: object) -> tuple[tuple[str, ...], str]:
    data = yaml.safe_load((SPECS / "paper.yaml").read_text())
    data.update(changes)
    w = world_from_mapping(data, path=SPECS / "paper.yaml", base_dir=SPECS)
    p = api.plan(api.spec_of_world(w), w, guide=False)
    warnings = preflight(p.automaton, w)
    return warnings, "\n".join(warnings)


@pytest.mark.parametrize("name", ["fig2", "fig3", "chain", "patrol", "stay", "window_avoid", "space"])
def test_worlds_inside_the_papers_assumptions_get_no_warning(name: str) -> None:
    w = api.load_world(SPECS / f"{name}.yaml")
    assert preflight(api.plan(api.spec_of_world(w), w).automaton, w) == ()


def test_paper_world_region_b_overlaps_o1_and_o2_in_the_modes_that_avoid_it() -> None:
    """docs/paper.md §2: ¬B on [0, τ1 + ta] makes B an avoided set of reach:A and task:A."""
    warnings, text = _paper()
    assert "modes reach:A, task:A: avoided sets B and O1 overlap" in text
    assert "modes reach:A, task:A: avoided sets B and O2 overlap" in text
    assert "modes reach:B, task:B: goal region B overlaps avoided set(s) O1" in text
    assert len([w for w in warnings if w.startswith("mode")]) == 3  # one line per finding, modes grouped
    assert len(warnings) == len(set(warnings))
    assert "δ" not in text  # δ auto lies below r̄ in every mode


def test_papers_delta_10_is_named_against_r_bar_and_reduced_in_task_modes() -> None:
    """docs/paper.md §1: r̄ = 0.4602 (O2–O9); δ = 10 puts the goals inside δ-shells."""
    _, text = _paper(controller={"k": 1, "delta": 10, "margin": 0.001})
    assert re.search(r"mode reach:B: δ = 10 ≥ r̄ = 0\.4[56]\d\d \(binding pair O2–O9\)", text)
    assert re.search(
        r"the centre of goal B lies in the δ-shell \(δ = 10\) of O1 \(0\.16\d+ from its surface\)", text
    )
    assert "mode task:A: δ = 10 reduced to" in text and "mode task:B: δ = 10 reduced to" in text
    assert "mode task:A: δ = 10 ≥" not in text  # task modes report the reduction instead


def test_start_on_a_ray_is_warned_about() -> None:
    """[0, −12] lies on M of O4 for goal A (docs/paper.md §5); the paper start [−4, 11] does not."""
    _, text = _paper(start=[0, -12])
    assert "the start [0.0, -12.0] lies 0° from the ray M of O4 behind it as seen from goal A" in text
    _, text = _paper()
    assert "ray" not in text
