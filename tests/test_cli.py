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
    "disjunction_no_branch_plannable": "F[0, 5] (!A | !B)\n",
    "disjunction_under_g": "G[0, 5] (A | F[0, 1] B)\n",
    "infeasible_deadlines": "F[0, 2] G[0, 3] A & F[0, 2] G[0, 3] B\n",
    "patrol_hold_too_long": "G[0, 10] F[0, 2] G[0, 3] A\n",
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
    result = CliRunner().invoke(main, ["compile", "specs/paper.mitl", "--hold-window", "paper"])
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
        assert json.loads(text)["schema"] == "mitlnav.plan.automaton"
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


@pytest.fixture(scope="module")
def paper_cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    traj = out / "paper.csv"
    result = CliRunner().invoke(main, ["simulate", "specs/paper.yaml", "--trajectory", str(traj), "--json"])
    return result, traj


def test_simulate_json_has_the_contract_keys(paper_cli_run):
    result, _ = paper_cli_run
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    for key in (
        "satisfied",
        "robustness",
        "horizon",
        "conjuncts",
        "events",
        "modes",
        "min_clearance",
        "peak_speed",
    ):
        assert key in data
    assert data["satisfied"] is True and data["robustness"] > 0
    assert set(data["events"]) == {"tau1", "tau2"}
    assert [m["name"] for m in data["modes"]][:4] == ["reach:A", "task:A", "reach:B", "task:B"]
    assert all({"text", "satisfied", "robustness"} <= set(c) for c in data["conjuncts"])


def test_check_agrees_with_simulate_on_the_written_csv(paper_cli_run):
    result, traj = paper_cli_run
    checked = CliRunner().invoke(main, ["check", "specs/paper.yaml", str(traj), "--json"])
    assert checked.exit_code == 0, checked.output
    a, b = json.loads(result.stdout), json.loads(checked.stdout)
    assert b["satisfied"] is True
    assert b["robustness"] == pytest.approx(a["robustness"], abs=1e-9)


def test_check_reads_the_wait_and_leave_labels_simulate_writes(tmp_path):
    traj = tmp_path / "wl.csv"
    run = CliRunner().invoke(main, ["simulate", "specs/wait_leave.yaml", "-t", str(traj), "--json"])
    assert run.exit_code == 0, run.output
    assert "wait:A" in traj.read_text() and "leave:A" in traj.read_text()
    checked = CliRunner().invoke(main, ["check", "specs/wait_leave.yaml", str(traj), "--json"])
    assert checked.exit_code == 0, checked.output
    assert json.loads(checked.stdout)["satisfied"] is True


def test_check_without_mode_labels_reduces_task_atoms_to_regions(paper_cli_run, tmp_path):
    _, traj = paper_cli_run
    lines = traj.read_text().splitlines()
    log = tmp_path / "log.csv"
    log.write_text("\n".join([lines[0]] + [ln.rsplit(",", 1)[0] + "," for ln in lines[1:]]) + "\n")
    result = CliRunner().invoke(main, ["check", "specs/paper.yaml", str(log)])
    assert result.exit_code == 0, result.output  # the region atoms hold on the same path


def test_check_a_violating_log_exits_1(paper_cli_run, tmp_path):
    _, traj = paper_cli_run
    lines = traj.read_text().splitlines()
    # move the robot through O1's centre at one sample
    t = lines[200].split(",")
    t[1], t[2] = "0", "5"
    lines[200] = ",".join(t)
    bad = tmp_path / "crash.csv"
    bad.write_text("\n".join(lines) + "\n")
    result = CliRunner().invoke(main, ["check", "specs/paper.yaml", str(bad)])
    assert result.exit_code == 1
    assert "VIOLATED" in result.stdout and "O1" in result.stdout


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        ("t,x1,mode\n0,0,\n1,0,\n", "dimension 2"),
        ("t,x1,x2,mode\n0,-4,11,,\n1,-4,11,\n", "column"),
        ("t,x1,x2,x3,mode\n0,0,0,0,\n1,0,0,0,\n", "dimension"),
        ("t,x1,x2,mode\n0,-4,11,\n0,-4,11,\n", "does not increase"),
        ("t,x1,x2,mode\n0,-4,11,\n1,nan,11,\n", "NaN"),
        ("t,x1,x2,mode\n0,-4,11,flying:A\n1,-4,11,\n", "mode"),
        ("stamp,x1,x2\n0,-4,11\n1,-4,11\n", "--time COL"),
        ("t,x1,x2,mode\n0,-4,11,\n1,-4,abc,\n", "number"),
        ("", "empty"),
    ],
)
def test_check_rejects_broken_csv_with_exit_2(content, fragment, tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    result = CliRunner().invoke(main, ["check", "specs/paper.yaml", str(f)])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"error: {f}")
    assert fragment.lower() in result.stderr.lower(), result.stderr


def _trapped_world(tmp_path: Path) -> Path:
    """Section V's world from the start [12, 8], where the unguided robot is trapped at the B/O2 corner."""
    text = Path("specs/paper.yaml").read_text(encoding="utf-8")
    text = text.replace("spec: paper.mitl", f"spec: {Path('specs/paper.mitl').resolve()}")
    text = text.replace("start: [-4, 11]", "start: [12, 8]")
    w = tmp_path / "trapped.yaml"
    w.write_text(text, encoding="utf-8")
    return w


def test_a_run_that_does_not_reach_done_exits_1_with_mode_time_and_reason(tmp_path, monkeypatch):
    import functools

    from mitlnav import api

    monkeypatch.setattr(api, "plan", functools.partial(api.plan, guide=False))  # the paper's automaton
    result = CliRunner().invoke(main, ["simulate", str(_trapped_world(tmp_path))])
    assert result.exit_code == 1, result.output
    assert "error: the plan did not complete (stalled in mode reach:A at t = " in result.stderr


def test_an_integrator_failure_is_a_run_time_failure_exit_1_not_bad_input(monkeypatch):
    from mitlnav import api
    from mitlnav.errors import SimulationError

    def fail(*args, **kwargs):
        raise SimulationError("the integrator failed in mode reach:A at t = 1.5: step size too small")

    monkeypatch.setattr(api, "run", fail)
    result = CliRunner().invoke(main, ["simulate", "specs/fig2.yaml"])
    assert result.exit_code == 1
    assert "error: the run failed: the integrator failed in mode reach:A at t = 1.5" in result.stderr


def test_compile_shows_the_planned_alternative_and_why_the_others_lost(tmp_path):
    spec = tmp_path / "either.mitl"
    spec.write_text("F[0, 10] (A | B)\n", encoding="utf-8")
    result = CliRunner().invoke(main, ["compile", str(spec), "--world", "specs/fig2.yaml"])
    assert result.exit_code == 0, result.output
    assert "disjunction: 2 alternatives (bounded DNF)" in result.output
    assert "  planned: F[0, 10] A  (chosen: least estimated travel)" in result.output
    assert "  not planned: F[0, 10] B  (estimated travel 6.32 s ≥ 3.62 s)" in result.output
