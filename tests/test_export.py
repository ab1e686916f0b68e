"""Exports: text, JSON (versioned, loads back), DOT (renders with Graphviz when present)."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from mitlnav import api
from mitlnav.errors import MitlError
from mitlnav.io import export


@pytest.fixture(scope="module")
def paper(paper_plan):
    return paper_plan.automaton


def test_text_shows_decomposition_and_mode_table(paper):
    text = export.to_text(paper)
    assert "◇[0,tu−ta] A ∧ □[τ1,τ1+ta] A ∧ □[0,τ1+ta] ¬B" in text
    assert "τ1 = first entry into A in [0, tu−ta]" in text
    for mode in ("reach:A", "task:A", "reach:B", "task:B", "done", "violated"):
        assert f"\n  {mode}" in text


def test_json_round_trip(paper):
    text = export.to_json(paper)
    data = json.loads(text)
    assert (data["schema"], data["version"]) == ("mitlnav.plan.automaton", 2)
    back = export.from_json(text)
    assert export.to_json(back) == text
    assert back.Q == paper.Q and back.x0 == paper.x0


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d.update(schema="other"), "not a mitlnav automaton"),
        (lambda d: d.update(version=99), "unsupported automaton version"),
        (lambda d: d.pop("modes"), "malformed"),
    ],
)
def test_json_bad_input(paper, mutate, message):
    data = export.to_dict(paper)
    mutate(data)
    with pytest.raises(MitlError, match=message):
        export.from_dict(data)


def test_json_syntax_error():
    with pytest.raises(MitlError, match="does not parse"):
        export.from_json("{")


def test_dot_has_every_mode_and_colours(paper):
    dot = export.to_dot(paper)
    assert dot.startswith('digraph "mitlnav"')
    for mode in paper.Q:
        assert f'"{mode}" [label=' in dot
    assert 'fillcolor="#d62728"' in dot  # violated is red
    assert dot.count("->") == paper.graph.number_of_edges() + 1


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz not installed")
def test_dot_renders_with_graphviz(paper, tmp_path):
    out = tmp_path / "a.svg"
    subprocess.run(["dot", "-Tsvg", "-o", str(out)], input=export.to_dot(paper), text=True, check=True)
    assert out.read_text().count('<g id="node') == len(paper.Q) + 1


def test_json_round_trip_keeps_wait_and_leave_modes_and_point_goals():
    h = api.plan(
        api.parse_spec("G[0,5] !A & F[6,12] A & G[14,20] !A"), api.load_world("specs/fig2.yaml")
    ).automaton
    back = export.from_json(export.to_json(h))
    assert [m.kind for m in back.modes()] == [m.kind for m in h.modes()]
    assert back.mode("leave:A").flow.point == h.mode("leave:A").flow.point
    assert back.guard("leave:A", "done").goal == h.guard("leave:A", "done").goal
    dot = export.to_dot(h)
    assert '"wait:A"' in dot and '"leave:A"' in dot and "standoff(A)" in dot


def test_the_format_registry_is_what_compile_offers(paper):
    from mitlnav.cli import compile_cmd

    choice = next(p for p in compile_cmd.params if p.name == "fmt")
    assert list(choice.type.choices) == list(export.FORMATS)
    assert export.render("text", paper) == export.to_text(paper)
    assert export.render("json", paper) == export.to_json(paper) + "\n"
    assert export.render("dot", paper, name="x") == export.to_dot(paper, name="x")
    with pytest.raises(MitlError, match="unknown automaton format 'svg'"):
        export.render("svg", paper)


def test_loading_and_rendering_an_automaton_does_not_import_networkx(paper, tmp_path):
    import sys

    path = tmp_path / "h.json"
    path.write_text(export.to_json(paper), encoding="utf-8")
    code = (
        "import sys; from mitlnav.io import export; "
        f"h = export.from_json(open({str(path)!r}, encoding='utf-8').read()); "
        "[export.render(f, h) for f in export.FORMATS]; print('networkx' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
