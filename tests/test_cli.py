"""The command line: exit codes, diagnostics with file:line:col and a caret, never a traceback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from mitlnav.cli import main

BAD_SPECS = {
    "unbalanced_open": "F[0, 5] (A & B\n",
    "unbalanced_close": "F[0, 5] A)\n",
    "punctual": "F[3, 3] A\n",
    "reversed": "F[5, 2] A\n",
    "negative_bound": "F[-1, 2] A\n",
    "unknown_operator": "F[0, 5] A => B\n",
    "bad_character": "F[0, 5] A ~ B\n",
    "undefined_constant": "let ta = 3\nF[0, tb] A\n",
    "missing_operand": "F[0, 5]\n",
    "empty": "# nothing here\n",
    "two_formulas": "F[0, 5] A\nF[0, 6] B\n",
    "disjunction_under_f": "F[0, 5] (A | B)\n",
    "disjunction_under_g": "G[0, 5] (A | B)\n",
    "infeasible_deadlines": "F[0, 5] G[0, 3] A & F[0, 6] G[0, 3] B\n",
    "hold_longer_than_window": "let ta = 8\nlet tu = 7\n!B U[0, tu] G[0, ta] A & F[0, 20] B\n",
    "cycle": "!B U[0, 5] A & !A U[0, 5] B\n",
    "unbounded_reach": "F A\n",
    "bare_atom": "A & F[0, 5] B\n",
    "until_lhs": "A U[0, 5] B\n",
    "division_by_zero": "let z = 0\nF[0, 5 / z] A\n",
    "unknown_name_in_world": "F[0, 5] Q\n",
    "obstacle_goal": "F[0, 5] O1\n",
}


@pytest.mark.parametrize("name", sorted(BAD_SPECS))
def test_bad_spec_gives_exit_2_position_and_caret(name, tmp_path):
    spec = tmp_path / f"{name}.mitl"
    spec.write_text(BAD_SPECS[name], encoding="utf-8")
    args = ["compile", str(spec)]
    if name in ("unknown_name_in_world", "obstacle_goal"):
        args += ["--world", "specs/fig2.yaml"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)  # no traceback
    err = result.stderr
    assert err.startswith(f"error: {spec}:"), err
    line, col = err.split(":", 3)[2:4] if err.count(":") >= 3 else ("", "")
    assert line.strip().isdigit(), err
    assert "^" in err, err


def test_compile_paper_text():
    result = CliRunner().invoke(main, ["compile", "specs/paper.mitl"])
    assert result.exit_code == 0
    assert "◇[0,tu−ta] A ∧ □[τ1,τ1+ta] A ∧ □[0,τ1+ta] ¬B ∧ ◇[τ1+ta,te] B ∧ □[τ2,τ2+tb] B" in result.output


def test_compile_with_world_warns_about_b_overlapping_obstacles():
    result = CliRunner().invoke(main, ["compile", "specs/paper.mitl", "--world", "specs/paper.yaml"])
    assert result.exit_code == 0
    assert "warning: modes reach:A, task:A: avoided sets B and O1 overlap" in result.stderr


@pytest.mark.parametrize("fmt", ["json", "dot"])
def test_compile_formats_and_output_file(fmt, tmp_path):
    out = tmp_path / f"paper.{fmt}"
    runner = CliRunner()
    result = runner.invoke(main, ["compile", "specs/paper.mitl", "--format", fmt, "-o", str(out)])
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    if fmt == "json":
        assert json.loads(text)["schema"] == "mitlnav.automaton"
    else:
        assert text.startswith("digraph")
    again = runner.invoke(main, ["compile", "specs/paper.mitl", "--format", fmt, "-o", str(out)])
    assert again.exit_code == 2 and "--force" in again.stderr
    assert (
        runner.invoke(
            main, ["compile", "specs/paper.mitl", "--format", fmt, "-o", str(out), "--force"]
        ).exit_code
        == 0
    )


def test_never_overwrites_the_input(tmp_path):
    spec = tmp_path / "s.mitl"
    spec.write_text("F[0, 5] A\n", encoding="utf-8")
    result = CliRunner().invoke(main, ["compile", str(spec), "-o", str(spec), "--force"])
    assert result.exit_code == 2 and "input" in result.stderr
    assert spec.read_text(encoding="utf-8") == "F[0, 5] A\n"


@pytest.mark.parametrize(
    "args",
    [
        ["compile", "no/such/spec.mitl"],
        ["compile", "specs/paper.mitl", "--world", "no/such/world.yaml"],
        ["simulate", "no/such/world.yaml"],
        ["check", "specs/paper.yaml", "no/such/traj.csv"],
        ["compile", "specs/paper.mitl", "--format", "pdf"],
    ],
)
def test_missing_files_and_bad_options_exit_2(args):
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output


def test_help_lists_commands():
    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0
    for cmd in ("compile", "simulate", "check"):
        assert cmd in result.output


def test_bad_world_file_names_the_key(tmp_path):
    w = tmp_path / "w.yaml"
    w.write_text(
        Path("specs/fig2.yaml")
        .read_text()
        .replace("radius: 10", "radius: -10")
        .replace("spec: fig2.mitl", f"spec: {Path('specs/fig2.mitl').resolve()}")
    )
    result = CliRunner().invoke(main, ["simulate", str(w)])
    assert result.exit_code == 2
    assert "workspace.radius" in result.stderr
