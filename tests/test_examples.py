"""Every example in specs/ compiles, and every world in specs/ simulates and satisfies its spec."""

from __future__ import annotations

from pathlib import Path

import pytest

from mitlnav import api
from mitlnav.io import export

SPECS = Path(__file__).resolve().parent.parent / "specs"
MITL = sorted(SPECS.glob("*.mitl"))
WORLDS = sorted(SPECS.glob("*.yaml"))


def test_there_are_examples():
    assert len(MITL) >= 8 and len(WORLDS) >= 8


@pytest.mark.parametrize("path", MITL, ids=lambda p: p.name)
def test_every_spec_compiles_to_a_valid_automaton(path):
    plan = api.plan(api.read_spec(path))
    h = plan.automaton
    h.validate()
    assert h.Q[-2:] == ("done", "violated")
    assert export.from_json(export.to_json(h)).Q == h.Q
    assert export.to_dot(h).startswith("digraph")
    assert "decomposition" in export.to_text(h)


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.name)
def test_every_world_is_satisfied(path):
    w = api.load_world(path)
    spec = api.spec_of_world(w)
    p = api.plan(spec, w)
    r = api.run(p, w)
    v = api.check(spec, r.trajectory, w)
    assert r.outcome == "done", r.reason
    assert v.satisfied is True and v.robustness > 0
    assert r.min_clearance > 0
