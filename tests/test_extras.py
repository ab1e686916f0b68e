"""The lean install (docs/install.md): without an extra a command falls back and says so once, or
refuses with exit 2 naming the extra; and the CLI items a newcomer meets first (compile's inputs,
--version)."""

from __future__ import annotations

import json
from importlib.metadata import version
from pathlib import Path

import pytest
from click.testing import CliRunner

from mitlnav import extras
from mitlnav.cli import main


@pytest.fixture
def without(monkeypatch):
    """``without("dask", "logs")``: the CLI behaves as if those extras were not installed."""

    def hide(*missing: str) -> None:
        real = extras.installed
        monkeypatch.setattr(extras, "installed", lambda extra: extra not in missing and real(extra))
        monkeypatch.setattr(extras, "_noted", set())

    return hide


def test_every_extra_names_a_library():
    assert set(extras.LIBRARY) == {"fast", "logs", "dask", "plot"}
    assert all(extras.installed(e) for e in extras.LIBRARY)  # the test extra installs every one


def test_scheduler_without_dask_is_exit_2_naming_the_extra(without):
    without("dask")
    r = CliRunner().invoke(
        main, ["sweep", "specs/paper.yaml", "--starts", "3", "--scheduler", "tcp://127.0.0.1:1"]
    )
    assert r.exit_code == 2, r.output
    assert r.stderr.startswith("error: --scheduler tcp://127.0.0.1:1: a Dask cluster needs distributed")
    assert "install 'mitlnav[dask]'" in r.stderr


def test_parquet_without_pyarrow_is_exit_2_naming_the_extra(without, tmp_path):
    without("logs")
    out = tmp_path / "run.parquet"
    r = CliRunner().invoke(main, ["simulate", "specs/fig2.yaml", "--trajectory", str(out)])
    assert r.exit_code == 2 and "install 'mitlnav[logs]'" in r.stderr, r.stderr
    assert not out.exists()
    r = CliRunner().invoke(main, ["sweep", "specs/fig2.yaml", "--starts", "2", "--out", str(out)])
    assert r.exit_code == 2 and "install 'mitlnav[logs]'" in r.stderr, r.stderr
    r = CliRunner().invoke(main, ["check", "specs/fig2.yaml", str(out)])
    assert r.exit_code == 2 and "install 'mitlnav[logs]'" in r.stderr, r.stderr


def test_plot_without_matplotlib_is_exit_2_naming_the_extra(without, tmp_path):
    without("plot")
    for args in (["simulate", "specs/fig2.yaml"], ["sweep", "specs/fig2.yaml", "--starts", "2"]):
        r = CliRunner().invoke(main, [*args, "--plot", str(tmp_path / "f.png")])
        assert r.exit_code == 2 and "install 'mitlnav[plot]'" in r.stderr, r.stderr
    assert not list(tmp_path.iterdir())


def test_check_without_pyarrow_reads_the_same_and_says_so_once(without, tmp_path):
    traj = tmp_path / "run.csv"
    assert CliRunner().invoke(main, ["simulate", "specs/fig2.yaml", "-t", str(traj)]).exit_code == 0
    with_arrow = CliRunner().invoke(main, ["check", "specs/fig2.yaml", str(traj), "--json"])
    without("logs")
    lean = CliRunner().invoke(main, ["check", "specs/fig2.yaml", str(traj), "--json"])
    assert lean.exit_code == with_arrow.exit_code == 0
    assert json.loads(lean.stdout) == json.loads(with_arrow.stdout)
    notes = [line for line in lean.stderr.splitlines() if line.startswith("note:")]
    assert notes == [
        "note: pyarrow is not installed: the log is read by the line reader (the same result, slower on "
        "large logs); install 'mitlnav[logs]' for Arrow's CSV reader and Parquet"
    ]


def test_monitor_without_pyarrow_gives_the_same_verdict(without, tmp_path):
    traj = tmp_path / "run.csv"
    assert CliRunner().invoke(main, ["simulate", "specs/fig2.yaml", "-t", str(traj)]).exit_code == 0
    text = traj.read_text(encoding="utf-8")
    full = CliRunner().invoke(main, ["monitor", "specs/fig2.yaml", "--json", "--block", "64"], input=text)
    without("logs")
    lean = CliRunner().invoke(main, ["monitor", "specs/fig2.yaml", "--json", "--block", "64"], input=text)
    assert lean.exit_code == full.exit_code == 0, lean.output
    assert lean.stdout == full.stdout
    assert sum(line.startswith("note:") for line in lean.stderr.splitlines()) == 1


def test_sweep_without_numba_and_dask_runs_here_and_says_so(without):
    without("fast", "dask")
    r = CliRunner().invoke(main, ["sweep", "specs/fig2.yaml", "--starts", "300", "--workers", "2"])
    assert r.exit_code in (0, 1), r.output
    notes = [line for line in r.stderr.splitlines() if line.startswith("note:")]
    assert len(notes) == 2 and "mitlnav[fast]" in notes[0] and "mitlnav[dask]" in notes[1], notes
    assert "in this process" in r.stdout


def test_version_comes_from_the_package_metadata():
    r = CliRunner().invoke(main, ["--version"])
    assert r.exit_code == 0
    assert r.output.strip() == f"mitlnav, version {version('mitlnav')}"
    import mitlnav

    assert mitlnav.__version__ == version("mitlnav")


def test_package_is_marked_typed():
    assert (Path(extras.__file__).parent / "py.typed").is_file()


def test_compile_takes_a_world_file_and_says_which_obstacles_it_adds():
    r = CliRunner().invoke(main, ["compile", "specs/lab.yaml"])
    assert r.exit_code == 0, r.output
    assert "world obstacles the formula does not name (shelf): avoided in every mode" in r.stdout
    assert "u_β(shelf, table)" in r.stdout


def test_compile_takes_a_spec_on_stdin():
    text = Path("specs/fig2.mitl").read_text(encoding="utf-8")
    r = CliRunner().invoke(main, ["compile", "-", "--world", "specs/fig2.yaml"], input=text)
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith("<stdin>: 1 visit(s)")
    bad = CliRunner().invoke(main, ["compile", "-"], input="F[0, 5] (A\n")
    assert bad.exit_code == 2 and bad.stderr.startswith("error: <stdin>:1:"), bad.stderr


def test_compile_refuses_two_worlds():
    r = CliRunner().invoke(main, ["compile", "specs/lab.yaml", "--world", "specs/fig2.yaml"])
    assert r.exit_code == 2 and "give the world once" in r.stderr, r.stderr
