"""Figures of a run (paper Figs. 5 and 6): two PNGs, valid and non-trivial, overwrite refusal, n > 2."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from mitlnav import api
from mitlnav.errors import MitlError
from mitlnav.io.plot import distance_path, plot_run
from mitlnav.world.loader import world_from_mapping

pytest.importorskip("matplotlib")


def small_world(n: int = 2, z0: float = 0.0):
    """Two goal regions and two obstacles; a reach, a hold, a reach and a converge (fast to simulate).
    For n > 2 the start is lifted to ``z0`` in the third coordinate."""
    pad = [0.0] * (n - 2)
    lift = [z0] + [0.0] * (n - 3) if n > 2 else []
    return world_from_mapping(
        {
            "formula": "F[0, 14] G[0, 2] B & (!B U[0, 6] G[0, 1] A) & G !O1 & G !O2",
            "workspace": {"radius": 10},
            "start": [-6.0, 5.0, *lift],
            "regions": {
                "A": {"center": [0.0, 0.0, *pad], "radius": 1.0, "task": "hold"},
                "B": {"center": [5.0, 4.0, *pad], "radius": 1.0, "task": {"converge": {"gain": 1.0}}},
            },
            "obstacles": {
                "O1": {"center": [-3.0, 1.5, *pad], "radius": 1.0},
                "O2": {"center": [3.0, 0.5, *pad], "radius": 1.0},
            },
            "controller": {"k": 1.0, "delta": "auto"},
        },
        path=f"<small world, n = {n}>",
    )


@pytest.fixture(scope="module")
def simulated():
    """World, plan and run of the 2-D small world, once for the module."""
    w = small_world(2)
    p = api.plan(api.spec_of_world(w), w)
    return w, p, api.run(p, w)


@pytest.fixture(scope="module")
def figures(simulated, tmp_path_factory: pytest.TempPathFactory):
    """The figures of the 2-D run and of a 3-D run (starting off the x₁x₂ plane), with the axes' titles."""
    from matplotlib.figure import Figure

    import mitlnav.io.plot

    out = tmp_path_factory.mktemp("figures")
    titles: dict[str, list[str]] = {}
    original = Figure.savefig

    def spy(self, fname, *args, **kwargs):
        staged = re.fullmatch(r"\.(.+)\.[^.]+\.part", Path(fname).name)  # the temporary file of a target
        titles[staged.group(1) if staged else Path(fname).name] = [ax.get_title() for ax in self.axes]
        return original(self, fname, *args, **kwargs)

    w, p, r = simulated
    w3 = small_world(3, z0=1.5)
    p3 = api.plan(api.spec_of_world(w3), w3)
    r3 = api.run(p3, w3)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Figure, "savefig", spy)
        mp.setattr(mitlnav.io.plot, "_DPI", 100)  # quicker than the 150 dpi of the committed figures
        written = plot_run(w, p.automaton, r, out / "run.png")
        written3 = plot_run(w3, p3.automaton, r3, out / "run3.png")
    return {"2": written, "3": written3, "run3": r3, "titles": titles, "dir": out}


def assert_png(path: Path) -> None:
    from matplotlib.image import imread

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = imread(path)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 400
    flat = img[..., :3].reshape(-1, 3)
    assert np.ptp(flat, axis=0).max() > 0.5  # not a single colour
    # more than background and black: the mode colours are there
    assert len(np.unique(np.round(flat[::31] * 255).astype(int), axis=0)) > 20


def test_writes_both_figures(simulated, figures) -> None:
    _, _, r = simulated
    assert r.outcome == "done", r.reason
    out = figures["dir"]
    assert figures["2"] == [out / "run.png", out / "run-distance.png"]
    for f in figures["2"]:
        assert_png(f)


def test_mode_colours_are_drawn(figures) -> None:
    """The first reach mode's colour (palette, as in the DOT export) appears in both figures."""
    from matplotlib.colors import to_rgb
    from matplotlib.image import imread

    from mitlnav.io.palette import mode_colour

    want = np.array(to_rgb(mode_colour("reach:A", 0)))
    for f in figures["2"]:
        img = imread(f)[..., :3]
        assert np.sum(np.all(np.abs(img - want) < 0.02, axis=-1)) > 200, f


def test_no_pyplot_figure_left_open(figures) -> None:
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []


def test_distance_path() -> None:
    assert distance_path(Path("a/fig.png")) == Path("a/fig-distance.png")


def test_refuses_to_overwrite_the_distance_figure(
    simulated, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mitlnav.io.plot

    monkeypatch.setattr(mitlnav.io.plot, "_DPI", 72)  # a quicker redraw; the figures are checked above
    w, p, r = simulated
    out = tmp_path / "run.png"
    twin = distance_path(out)
    twin.write_bytes(b"keep me")
    with pytest.raises(MitlError, match="run-distance.png.*exists.*--force"):
        plot_run(w, p.automaton, r, out)
    assert twin.read_bytes() == b"keep me"
    assert not out.exists()  # nothing written when refusing
    assert plot_run(w, p.automaton, r, out, force=True) == [out, twin]
    assert_png(twin)


def test_refuses_to_overwrite_the_first_figure(simulated, tmp_path: Path) -> None:
    w, p, r = simulated
    out = tmp_path / "run.png"
    out.write_bytes(b"keep me")
    with pytest.raises(MitlError, match="exists"):
        plot_run(w, p.automaton, r, out)
    assert out.read_bytes() == b"keep me"
    assert not distance_path(out).exists()


def test_missing_folder_is_a_user_error(simulated, tmp_path: Path) -> None:
    w, p, r = simulated
    with pytest.raises(MitlError, match="does not exist"):
        plot_run(w, p.automaton, r, tmp_path / "nowhere" / "run.png")


def test_three_dimensional_world_is_projected(figures) -> None:
    r3 = figures["run3"]
    assert r3.trajectory.dimension == 3 and r3.outcome == "done", r3.reason
    assert np.ptp(r3.trajectory.x[:, 2]) > 1.0  # the run really leaves the x1x2 plane
    for f in figures["3"]:
        assert_png(f)
    titles = figures["titles"]
    assert any("projection" in t for t in titles["run3.png"])
    assert not any("projection" in t for t in titles["run.png"])
    assert any("distance" in t for t in titles["run-distance.png"])
