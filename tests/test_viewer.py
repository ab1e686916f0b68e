"""Viewer files out (mitlnav.io.viewer, ``simulate --rrd``, ``sweep --rrd``), read back with Rerun's own reader.

The entities and their counts are those docs/logs.md lists: the scene (workspace, regions, obstacles
and the grown sets), the trajectory, the mode and events as text on their own entities, distances,
clearances and each conjunct's robustness as numeric series.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
from click.testing import CliRunner

pytest.importorskip("rerun")

import rerun.chunk  # noqa: E402

from mitlnav import api  # noqa: E402
from mitlnav.cli import main  # noqa: E402


def _rows(path: Path) -> Counter[str]:
    """Rows per entity of the recording in ``path``, as Rerun's reader returns them."""
    reader = rerun.chunk.RrdReader(str(path))
    assert [r.application_id for r in reader.recordings()] == ["mitlnav"]
    rows: Counter[str] = Counter()
    for chunk in reader.stream():
        if not chunk.entity_path.startswith("/__"):
            rows[chunk.entity_path] += chunk.num_rows
    return rows


def test_the_paper_run_opens_with_the_entities_the_docs_list(tmp_path: Path) -> None:
    out = tmp_path / "paper.rrd"
    csv = tmp_path / "paper.csv"
    r = CliRunner().invoke(
        main, ["simulate", "specs/paper.yaml", "--rrd", str(out), "--trajectory", str(csv)]
    )
    assert r.exit_code == 0, r.output
    rows = _rows(out)
    world = api.load_world("specs/paper.yaml")
    samples = len(csv.read_text().splitlines()) - 1
    scene = {"/world/workspace", "/world/start", "/world/path"}
    scene |= {f"/world/regions/{n}" for n in world.regions}
    scene |= {f"/world/obstacles/{n}" for n in world.obstacles} | {
        f"/world/grown/{n}" for n in world.obstacles
    }
    assert all(rows[e] == 1 for e in scene), {e: rows[e] for e in scene}
    assert rows["/world/robot"] == samples
    assert rows["/mode"] == 5  # reach:A, task:A, reach:B, task:B, done
    assert rows["/events"] == 2  # τ1, τ2
    assert all(rows[f"/distance/{n}"] == samples for n in world.regions)
    assert all(rows[f"/clearance/{n}"] == samples for n in world.obstacles)
    robustness = sorted(e for e in rows if e.startswith("/robustness/"))
    assert robustness[:2] == ["/robustness/O1", "/robustness/O10"] and "/robustness/line7" in robustness
    assert len(robustness) == 12 and all(rows[e] >= 1 for e in robustness)  # 2 spec conjuncts, 10 obstacles
    assert rows["/verdict"] == 1
    again = CliRunner().invoke(main, ["simulate", "specs/paper.yaml", "--rrd", str(out)])
    assert again.exit_code == 2 and "file exists; pass --force" in again.stderr


def test_a_sweep_map(tmp_path: Path) -> None:
    out = tmp_path / "sweep.rrd"
    r = CliRunner().invoke(
        main, ["sweep", "specs/paper.yaml", "--starts", "3", "--workers", "1", "--rrd", str(out)]
    )
    assert r.exit_code in (0, 1), r.output
    rows = _rows(out)
    assert rows["/sweep/starts"] == 1 and rows["/sweep/robustness"] == 3 and rows["/world/regions/A"] == 1


def test_a_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import builtins

    real = builtins.__import__

    def no_rerun(name: str, *args: object, **kw: object) -> object:
        if name.startswith("rerun"):
            raise ImportError(name)
        return real(name, *args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(builtins, "__import__", no_rerun)
    r = CliRunner().invoke(main, ["simulate", "specs/paper.yaml", "--rrd", str(tmp_path / "x.rrd")])
    assert r.exit_code == 2 and "needs the ros extra: pip install 'mitlnav[ros]'" in r.stderr
    assert not (tmp_path / "x.rrd").exists()
