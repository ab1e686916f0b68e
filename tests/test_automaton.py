"""The hybrid automaton (Def. 4) of the paper's formula (37) is the automaton of Fig. 4."""

from __future__ import annotations

import networkx as nx
import pytest

from mitlnav import api
from mitlnav.io.export import flow_text
from mitlnav.plan.automaton import AutomatonError, HybridAutomaton


@pytest.fixture(scope="module")
def paper() -> HybridAutomaton:
    return api.plan(api.read_spec("specs/paper.mitl"), hold_window="paper").automaton


def test_fig4_modes_and_order(paper):
    assert paper.Q == ("reach:A", "task:A", "reach:B", "task:B", "done", "violated")
    assert paper.q0 == "reach:A"
    path = nx.shortest_path(paper.graph, "reach:A", "done")
    assert path == ["reach:A", "task:A", "reach:B", "task:B", "done"]


def test_fig4_flows(paper):
    obstacles = tuple(f"O{i}" for i in range(1, 11))
    a = paper.f("reach:A")
    assert (a.attract, a.deadline.offset, a.avoid) == ("A", 7.0, ("B", *obstacles))
    ta = paper.f("task:A")
    assert (ta.task, ta.avoid) == ("A", ("B", *obstacles))  # B avoided through task A (CDC Fig. 3)
    b = paper.f("reach:B")
    assert (b.attract, b.deadline.offset, b.avoid) == ("B", 22.0, obstacles)
    tb = paper.f("task:B")
    assert (tb.task, tb.avoid) == ("B", obstacles)  # u_β in task modes too (docs/paper.md §4)


def test_fig4_guards_events_and_violations(paper):
    g = paper.guard("reach:A", "task:A")
    assert (g.kind, g.region) == ("enter", "A")
    assert paper.rho("reach:A", "task:A").event == "tau1"
    assert paper.rho("reach:B", "task:B").event == "tau2"
    assert paper.guard("task:A", "reach:B").kind == "elapsed"
    assert paper.guard("task:A", "reach:B").time.event == "tau1"
    for q in ("reach:A", "reach:B"):
        v = paper.guard(q, "violated")
        assert v.kind == "violation" and v.time is not None  # deadline expiry
    assert paper.delta("reach:A", "tau1") == "task:A"
    assert paper.delta("reach:A", "violation") == "violated"
    assert paper.E[:2] == ("tau1", "tau2")
    assert paper.Inv("task:B").until.event == "tau2"


def test_decomposition_text_is_the_papers(paper):
    assert paper.decomposition == (
        "◇[0,tu−ta] A ∧ □[τ1,τ1+ta] A ∧ □[0,τ1+ta] ¬B ∧ ◇[τ1+ta,te] B ∧ □[τ2,τ2+tb] B ∧ ⋀ □¬Oᵢ (O1..O10)"
    )
    assert paper.decomposition_numeric.startswith("◇[0,7] A ∧ □[τ1,τ1+3] A ∧ □[0,τ1+3] ¬B ∧ ◇[τ1+3,22] B")


def test_fig2_and_fig3_shapes():
    fig2 = api.plan(api.read_spec("specs/fig2.mitl")).automaton
    assert fig2.Q[:2] == ("reach:A", "task:A")
    fig3 = api.plan(api.read_spec("specs/fig3.mitl")).automaton
    assert fig3.Q[:2] == ("reach:A", "reach:B")
    assert "B" in fig3.f("reach:A").avoid and "B" not in fig3.f("reach:B").avoid  # eq. (36)


def test_repeated_visits_get_numbered_modes():
    h = api.plan(api.parse_spec("F[0, 5] (A & F[0, 5] (B & F[0, 5] A))")).automaton
    assert h.Q[:3] == ("reach:A", "reach:B", "reach:A#2")


def test_world_obstacles_are_avoided_in_every_mode():
    w = api.load_world("specs/fig2.yaml")
    h = api.plan(api.parse_spec("F[0, 10] A"), w).automaton
    assert h.f("reach:A").avoid == ("O1", "O2")
    assert h.x0 == tuple(w.start) and h.X == "R^2"


def test_validate_rejects_a_broken_graph(paper):
    g = paper.graph.copy()
    g.remove_edge("reach:A", "violated")
    with pytest.raises(AutomatonError, match="violation"):
        HybridAutomaton.from_graph(g, paper.initial).validate()
    with pytest.raises(AutomatonError, match="initial"):
        HybridAutomaton.from_graph(paper.graph, "nowhere").validate()


def test_compact_names_keep_every_set():
    from mitlnav.plan.automaton import compact_names as _compact

    assert _compact(("O1", "O2")) == "O1, O2"
    assert _compact(("B", "O1", "O2", "O3", "X")) == "B, O1..O3, X"
    assert _compact(("O1", "O3", "O4")) == "O1, O3, O4"
    assert _compact(()) == ""


def _fig2():
    return api.load_world("specs/fig2.yaml")


def test_wait_and_leave_modes_have_the_shape_validate_asks_for():
    h = api.plan(api.parse_spec("G[0,5] !A & F[6,12] A & G[14,20] !A"), _fig2()).automaton
    assert [m.kind for m in h.modes()] == ["wait", "reach", "leave", "done", "violated"]
    wait, leave = h.mode("wait:A"), h.mode("leave:A")
    assert h.guard("wait:A", "reach:A").kind == "elapsed" and flow_text(wait.flow) == "0"
    g = h.guard("leave:A", "done")
    assert g.kind == "enter" and g.goal == leave.flow.point and leave.flow.point.center is not None
    assert leave.invariant.until.offset <= 14.0


def test_validate_rejects_a_mode_that_starts_inside_a_set_it_avoids():
    from mitlnav.plan.automaton import Guard, Reset
    from mitlnav.plan.bounds import At

    h = api.plan(api.parse_spec("G[5,8] A & G[10,15] !A"), _fig2()).automaton
    g = h.graph.copy()
    g.remove_node("leave:A")
    g.add_edge("task:A", "done", guard=Guard("elapsed", time=At(8.0)), reset=Reset())
    broken = HybridAutomaton.from_graph(g, h.initial, start=h.start, balls=h.balls)
    with pytest.raises(AutomatonError, match="done avoids A but may start with the robot inside it"):
        broken.validate()


def test_a_start_inside_a_region_avoided_later_begins_with_a_leave():
    from mitlnav.world.loader import world_from_mapping

    w = world_from_mapping(
        {
            "formula": "F[0, 10] A",
            "workspace": {"radius": 10},
            "start": [-4, 3.2],
            "regions": {"A": {"center": [4, 2], "radius": 1}, "B": {"center": [-4, 3], "radius": 1}},
            "obstacles": {"O1": {"center": [0, 0], "radius": 1.5}},
        }
    )
    h = api.plan(api.parse_spec("G[3,10] !B & F[0,10] A"), w).automaton
    assert h.q0 == "leave:B" and "B" in h.f("reach:A").avoid
