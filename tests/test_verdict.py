"""Verdicts on the original formula: per conjunct, three-valued, explained (mitlnav.check.verdict)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mitlnav.check.verdict import check
from mitlnav.errors import SpecError
from mitlnav.mitl.parser import parse
from mitlnav.trajectory import Trajectory
from mitlnav.world.model import Ball, Circle, Converge, Obstacle, Region, World

CENTERS = [[0, 5], [6, 3], [-6, 3], [0, -7], [6, -5], [-6, -5], [10, 0], [-10, 0], [3, -0.9], [-3, -0.9]]
RADII = [3, 2, 2, 3, 2, 2, 2, 2, 2, 2]
WORLD = World(
    15.0,
    (-4.0, 11.0),
    {"A": Region("A", Ball((0.0, 0.0), 1.0), Circle()), "B": Region("B", Ball((3.0, 4.0), 2.0), Converge())},
    {
        f"O{i + 1}": Obstacle(f"O{i + 1}", Ball(tuple(map(float, c)), float(r)))
        for i, (c, r) in enumerate(zip(CENTERS, RADII, strict=True))
    },
)
SPEC = """let ta = 3
let tb = 3
F[0, 22 + tb] G[0, tb] B
  & (!B U[0, 10] G[0, ta] A)
  & G !O1"""


def mission(n: int = 3001, t_end: float = 30.0, enter_b_early: bool = False) -> Trajectory:
    """Reach A by 4 s, circle it until 7 s (task:A), reach B by 10 s, converge until 13 s (task:B), rest."""
    t = np.linspace(0.0, t_end, n)
    x = np.empty((n, 2))
    mode = np.empty(n, dtype=object)

    def path(mask: np.ndarray, t0: float, t1: float, pts: list[list[float]]) -> None:
        s = (t[mask] - t0) / (t1 - t0) * (len(pts) - 1)
        p = np.asarray(pts, dtype=float)
        x[mask, 0] = np.interp(s, np.arange(len(pts)), p[:, 0])
        x[mask, 1] = np.interp(s, np.arange(len(pts)), p[:, 1])

    first = [[-4, 11], [-3.6, 7.6], [-3.4, 3.4], [-1.2, 1.0], [-0.999, 0.0]]
    if enter_b_early:  # detour through B (x = [3, 4] at t = 2) on the way to A
        first = [[-4, 11], [2.0, 7.0], [3.0, 4.0], [1.0, 0.9], [-0.999, 0.0]]
    m = t < 4
    path(m, 0, 4, first)
    mode[m] = "reach:A"
    m = (t >= 4) & (t < 7)
    ang = math.pi - (t[m] - 4) * 2.0 / 0.999
    x[m] = 0.999 * np.stack((np.cos(ang), np.sin(ang)), axis=1)
    mode[m] = "task:A"
    a_end = 0.999 * np.array([math.cos(math.pi - 6 / 0.999), math.sin(math.pi - 6 / 0.999)])
    m = (t >= 7) & (t < 10)
    path(m, 7, 10, [a_end.tolist(), [1.5, 1.2], [2.0, 2.3]])
    mode[m] = "reach:B"
    m = (t >= 10) & (t < 13)
    path(m, 10, 13, [[2.0, 2.3], [3.0, 4.0]])
    mode[m] = "task:B"
    m = t >= 13
    x[m] = [3.0, 4.0]
    mode[m] = "done"
    return Trajectory(t, x, tuple(mode.tolist()))


def test_a_good_run_satisfies_every_conjunct_and_world_obstacle() -> None:
    phi = parse(SPEC, "spec.mitl")
    v = check(phi, mission(), WORLD, source_text=SPEC)
    assert v.satisfied is True
    texts = [c.text for c in v.conjuncts]
    assert texts[:3] == ["F[0, 25] G[0, 3] B", "!B U[0, 10] G[0, 3] A", "G !O1"]
    # every world obstacle the spec does not name is checked as well
    assert texts[3:] == [f"G !O{i} (world obstacle)" for i in range(2, 11)]
    assert [c.origin for c in v.conjuncts[3:]] == ["world obstacle"] * 9
    f, u, o1 = v.conjuncts[:3]
    assert f.status == "satisfied" and f.witness == pytest.approx(10.0, abs=0.011)
    assert "B's task" in f.explanation and "deadline 25 s" in f.explanation
    assert u.status == "satisfied" and u.witness == pytest.approx(4.0, abs=0.011)
    assert u.explanation.startswith("A's task began at t = 4.00 s (deadline 10 s), B avoided until then")
    # unbounded G: holds on [0, T]
    assert o1.status == "holds on [0.00, 30.00]" and o1.satisfied is True
    assert o1.explanation.startswith("obstacle O1: minimum clearance")
    assert o1.robustness == pytest.approx(
        min(c.robustness for c in v.conjuncts if c.text.startswith("G !O1"))
    )
    assert v.robustness == min(c.robustness for c in v.conjuncts)
    assert f.span.line == 3 and u.span.line == 4


def test_entering_b_before_a_is_explained() -> None:
    phi = parse(SPEC, "spec.mitl")
    v = check(phi, mission(enter_b_early=True), WORLD)
    assert v.satisfied is False
    u = v.conjuncts[1]
    assert u.status == "violated" and u.satisfied is False
    assert u.first_failure is not None and 1.0 < u.first_failure < 2.0
    assert u.explanation.startswith(f"B entered at t = {u.first_failure:.2f} s, before A's task began")
    # the detour also cuts through O1
    o1 = v.conjuncts[2]
    assert o1.status == "violated" and o1.explanation.startswith("obstacle O1 entered at t = ")


def test_a_short_trace_is_undecided_not_violated() -> None:
    full = mission()
    keep = full.t <= 6.0
    short = Trajectory(full.t[keep], full.x[keep], tuple(np.array(full.mode, dtype=object)[keep].tolist()))
    v = check(parse(SPEC, "spec.mitl"), short, WORLD)
    f, u = v.conjuncts[:2]
    assert f.status == "undecided" and f.satisfied is None
    assert u.status == "undecided"  # A's task started at 4 s but has not run for 3 s yet
    assert f.robustness_bounds[0] == -math.inf and f.robustness_bounds[1] == math.inf
    assert v.satisfied is None
    assert "before the horizon 28 s" in f.explanation


def test_missing_task_mode_violates_the_task_atom() -> None:
    """Labels present but no task:A: A's task never ran, so G[0, 3] A (a Q atom) never holds."""
    traj = mission()
    modes = tuple("reach:B" if m == "task:A" else m for m in traj.mode)
    v = check(parse(SPEC, "spec.mitl"), Trajectory(traj.t, traj.x, modes), WORLD)
    u = v.conjuncts[1]
    assert u.status == "violated" and u.robustness == -math.inf


def test_json_and_render() -> None:
    v = check(parse(SPEC, "spec.mitl"), mission(), WORLD)
    out = v.to_json()
    assert {"satisfied", "robustness", "horizon", "conjuncts"} <= set(out)
    assert out["horizon"] == "inf" and out["decision_horizon"] == 28.0  # G !O1 is unbounded
    c0 = out["conjuncts"][0]
    assert {"text", "satisfied", "robustness", "status", "explanation", "first_failure"} <= set(c0)
    json.dumps(out, allow_nan=False)  # strictly valid JSON
    text = v.render()
    assert text.splitlines()[0].startswith("verdict: SATISFIED")
    assert "line 3: F[0, 25] G[0, 3] B" in text and "G !O10 (world obstacle)" in text


def test_unknown_atom_error_points_into_the_source() -> None:
    text = "F[0, 5] A & G !Nope"
    with pytest.raises(SpecError) as e:
        check(parse(text, "s.mitl"), mission(101), WORLD, source_text=text)
    msg = e.value.render()
    assert "1:16: unknown atom 'Nope'" in msg and "^" in msg


def test_robustness_and_boolean_verdicts_agree_in_sign() -> None:
    v = check(parse(SPEC, "spec.mitl"), mission(), WORLD)
    for c in v.conjuncts:
        if c.status == "satisfied":
            assert c.robustness >= 0
        if c.status == "violated":
            assert c.robustness <= 0


def test_the_verdict_is_at_the_start_of_the_trace() -> None:
    """A log that starts at t0 = 5 s gets the same verdict as the same run started at 0 (time-invariance)."""
    phi = parse(SPEC, "spec.mitl")
    base = mission(1501)
    late = Trajectory(base.t + 5.0, base.x, base.mode)
    a, b = check(phi, base, WORLD), check(phi, late, WORLD)
    assert a.satisfied is b.satisfied is True
    for ca, cb in zip(a.conjuncts, b.conjuncts, strict=True):
        assert ca.status.split(" on ")[0] == cb.status.split(" on ")[0]
        assert cb.robustness == pytest.approx(ca.robustness, abs=1e-9)
        if ca.witness is not None:
            assert cb.witness == pytest.approx(ca.witness + 5.0)


def test_a_trace_short_by_a_rounding_error_shows_the_digits_and_one_robustness_convention():
    from mitlnav import api

    world = World(10.0, (0.0, 0.0), {"C": Region("C", Ball((5.0, 5.0), 1.0), None)}, {})
    t = np.array([0.0, 1.5, 4.5 * (1 - 1e-15)])
    v = api.check(api.parse_spec("F[0, 4.5] C & F[0, 1] !C"), t, np.zeros((3, 2)), world)
    c = v.conjuncts[0]
    assert c.status == "undecided"
    assert c.explanation.startswith("the trace ends at T = 4.499999999999996 s, before the horizon 4.5 s")
    # robustness: the finite-trace value (minimum over the conjuncts); bounds: the completions' minima
    assert v.robustness == min(k.robustness for k in v.conjuncts)
    assert v.robustness_bounds == (
        min(k.robustness_bounds[0] for k in v.conjuncts),
        min(k.robustness_bounds[1] for k in v.conjuncts),
    )
    assert v.robustness_bounds[0] <= v.robustness_bounds[1]
    assert "any continuation: between" in v.render().splitlines()[0]


def _all_atoms_at_once(phi, traj: Trajectory, world: World, interpolation: str):  # type: ignore[no-untyped-def]
    """The verdict as it was computed before the conjunct-by-conjunct evaluation: every atom of every
    conjunct built at once on the refined trace, one memo shared by the conjuncts."""
    from mitlnav.check import verdict as vd
    from mitlnav.check.atoms import atom_balls, atom_signals_of, base_name, coarse_sampling

    parts = vd.conjunct_parts(phi, world)
    tagged = [p[1] for p in parts]
    atoms = atom_signals_of(tagged, traj, world, interpolation)  # type: ignore[arg-type]
    t0, end = float(traj.t[0]), float(traj.t[-1])
    coarse = coarse_sampling(
        traj,
        [(base_name(n), b) for n, b in atom_balls(tagged, world).items()],
        interpolation,  # type: ignore[arg-type]
    )
    ctx = vd._Ctx(atoms, (t0, end), traj, world, {})
    results = tuple(vd._conjunct(c, ct, o, ctx) for c, ct, o in parts)
    return vd.assemble(phi, results, t0, end, interpolation, vd.trace_notes(t0, coarse))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("interpolation", ["geometric", "robustness"])
def test_conjunct_by_conjunct_equals_all_atoms_at_once_on_random_logs(seed: int, interpolation: str) -> None:
    """Building each conjunct's atoms on its own (and freeing them) changes no verdict, robustness or text."""
    rng = np.random.default_rng(seed)
    base = mission(n=int(rng.integers(200, 2000)), t_end=float(rng.uniform(12.0, 35.0)))
    x = base.x + rng.normal(0.0, float(rng.uniform(0.0, 0.6)), base.x.shape)
    modes = list(base.mode)
    for i in rng.integers(0, len(modes), 20):  # some labels dropped: task atoms false there
        modes[int(i)] = ""
    traj = Trajectory(base.t, x, tuple(modes))
    phi = parse(SPEC)
    got = check(phi, traj, WORLD, interpolation=interpolation)  # type: ignore[arg-type]
    want = _all_atoms_at_once(phi, traj, WORLD, interpolation)
    assert got.to_json() == want.to_json()
    assert got.render() == want.render()
    for a, b in zip(got.conjuncts, want.conjuncts, strict=True):
        assert math.copysign(1, a.robustness) == math.copysign(1, b.robustness)
        assert a.robustness_bounds == b.robustness_bounds
