"""The simulator on the paper's Section V and beyond (issue: worlds, controllers, simulator).

Every run here is checked against the *original* formula by the dense-time monitor.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from mitlnav import api
from mitlnav.world.loader import world_from_mapping

SPECS = Path(__file__).resolve().parent.parent / "specs"


def run_world(w, *, guide=True, engine="auto"):
    spec = api.spec_of_world(w)
    p = api.plan(spec, w, guide=guide)
    r = api.run(p, w, engine=engine)
    return p, r, api.check(spec, r.trajectory, w)


def paper_variant(**changes):
    import yaml

    data = yaml.safe_load((SPECS / "paper.yaml").read_text())
    data.update(changes)
    return world_from_mapping(data, path=SPECS / "paper.yaml", base_dir=SPECS)


@pytest.fixture(scope="module")
def paper(paper_plan, paper_run):
    return (paper_plan, *paper_run)


def test_paper_world_satisfies_37_with_positive_robustness(paper):
    p, r, v = paper
    assert r.outcome == "done"
    assert v.satisfied is True and v.robustness > 0
    assert r.events["tau1"] < 10 - 3  # A entered before t_u − t_a
    assert r.events["tau2"] < 22  # B entered before t_e
    assert r.min_clearance > 0
    assert [m.name for m in r.modes] == ["reach:A", "task:A", "reach:B", "task:B", "done"]
    assert math.isclose(r.trajectory.duration, 28.0)  # horizon t_e + 2 t_b


def test_paper_world_warns_that_b_overlaps_the_obstacles(paper):
    p, r, v = paper
    assert any("B and O1 overlap" in w for w in p.warnings)
    assert any("B and O2 overlap" in w for w in p.warnings)


def test_trajectory_is_finite_increasing_and_dense_in_space(paper):
    _, r, _ = paper
    t, x = r.trajectory.t, r.trajectory.x
    assert np.all(np.isfinite(x)) and np.all(np.diff(t) > 0)
    moving = np.linalg.norm(np.diff(x, axis=0), axis=1)
    assert moving.max() < 0.1  # consecutive samples close in space
    labels = set(r.trajectory.mode)
    assert {"reach:A", "task:A", "reach:B", "task:B", "done"} <= labels


def test_events_match_mode_switches(paper):
    _, r, _ = paper
    spans = {m.name: (m.start, m.end) for m in r.modes}
    assert spans["task:A"][0] == r.events["tau1"]
    assert spans["task:B"][0] == r.events["tau2"]
    assert spans["task:A"][1] - spans["task:A"][0] == pytest.approx(3.0, abs=1e-6)


def test_cdc_variant_is_satisfied():
    _, r, v = run_world(api.load_world(SPECS / "paper_cdc.yaml"))
    assert r.outcome == "done" and v.satisfied and v.robustness > 0 and r.min_clearance > 0


def test_papers_delta_10_warns_and_still_completes():
    """δ = 10 (Section V) against r̄ = 0.4602 (docs/paper.md §1): warned, and the run still completes and
    satisfies (37), because the task modes keep their δ-shells off the task's ball (docs/numerics.md §5)
    and guidance routes the reaches; without stiffness blowing up the evaluation count."""
    w = paper_variant(controller={"k": 1, "delta": 10, "margin": 0.001})
    # solve_ivp: task B sits deep in O1's δ-shell (δ = 10), the stiffest run of the suite, where the two
    # RK45 engines' step controls part ways (docs/numerics.md §1); the lockstep engine may stall there
    p, r, v = run_world(w, engine="reference")
    assert any("δ = 10 ≥ r̄" in x for x in p.warnings)
    assert any("reduced to" in x and "task mode at A" in x for x in p.warnings)
    assert r.outcome == "done", r.reason
    assert v.satisfied is True and v.robustness > 0 and r.min_clearance > 0
    assert r.rhs_evaluations < 50_000  # a few thousand; the budget is 2 000 000
    assert np.all(np.isfinite(r.trajectory.x))


def test_start_on_a_ray_neither_collides_nor_stalls():
    """Paper world, start [0, −12] lies on M_4 for goal A (docs/paper.md §5)."""
    w = paper_variant(start=[0, -12])
    p, r, v = run_world(w)
    assert r.outcome == "done"
    assert r.min_clearance > 0 and v.satisfied


def test_trap_where_b_meets_o2_ends_within_seconds_with_a_clear_outcome():
    """Paper world, start [12, 8]: the B-avoidance field traps a naive (unguided) run at the B/O2 corner
    (docs/paper.md §2); the progress watchdog ends it and names the sets (docs/numerics.md §3)."""
    w = paper_variant(start=[12, 8])
    p, r, v = run_world(w, guide=False)
    assert any("B and O2 overlap" in x for x in p.warnings)  # warned before the run
    assert r.outcome == "stalled" and "simulated time stopped advancing" in r.reason
    # the progress check fired, long before the evaluation budget (2 000 000) or the wall-time limit
    assert r.rhs_evaluations <= 20_000
    assert "reach:A" in r.reason and "B" in r.reason and "O2" in r.reason
    assert v.satisfied is False
    assert r.trajectory.mode[-1] == "violated"
    # with guidance (the default) the same start goes around B ∪ O2 through via-points
    p, r, v = run_world(w)
    assert p.guidance and r.outcome == "done" and v.satisfied


def test_a_stall_within_the_first_progress_window_is_not_replayed_for_ever(
    paper_world, paper_plan, monkeypatch
):
    """A start inside B (an avoided set of the first mode) collapses the step size at once, so the
    progress checkpoint already sits in the collapse; the replay of the path into the stall is
    bounded (docs/numerics.md §3). It used to crawl for 10⁷ evaluations (256 s)."""
    import mitlnav.control.simulate as sim

    calls = 0
    real = sim.solve_ivp

    def counting(fun, *args, **kwargs):
        def counted(t, x):
            nonlocal calls
            calls += 1
            return fun(t, x)

        return real(counted, *args, **kwargs)

    monkeypatch.setattr(sim, "solve_ivp", counting)
    p = paper_plan
    start = np.array([3.15168761, 4.13989742])  # 0.2 from B's centre: inside B
    r = sim.simulate(p.automaton, paper_world, x0=start, t_final=api.simulation_horizon(p))
    assert r.outcome == "stalled" and "simulated time stopped advancing" in r.reason
    assert calls <= 2 * 8_000 + 4_000  # the watched pass, then a replay of at most 8 000 + 4 000
    assert r.trajectory.t[0] == 0.0 and np.all(np.diff(r.trajectory.t) > 0)
    assert np.all(np.isfinite(r.trajectory.x))


def test_three_dimensional_world_is_satisfied():
    _, r, v = run_world(api.load_world(SPECS / "space.yaml"))
    assert r.trajectory.dimension == 3
    assert r.outcome == "done" and v.satisfied and v.robustness > 0 and r.min_clearance > 0


@pytest.mark.parametrize("name", ["fig2", "fig3", "chain", "patrol", "stay", "window_avoid"])
def test_example_worlds_are_satisfied(name):
    _, r, v = run_world(api.load_world(SPECS / f"{name}.yaml"))
    assert r.outcome == "done", r.reason
    assert v.satisfied and v.robustness > 0


def test_missed_deadline_goes_to_violated():
    """A phase override that breaks eq. (9) (l too small) and a weak gain: A is not reached in time."""
    import yaml

    data = yaml.safe_load((SPECS / "fig2.yaml").read_text())
    data["controller"] = {"k": 0.01, "phases": {"A": {"rho0": 400, "rho_inf": 1e-9, "l": 0.01}}}
    data["robot"] = {"max_speed": None}  # the paper's unbounded robot: the run, not the preflight, fails
    w = world_from_mapping(data, path=SPECS / "fig2.yaml", base_dir=SPECS)
    _, r, v = run_world(w)
    assert any("eq. (9) fails" in n for n in r.notes)
    assert r.outcome == "violated" and "not entered by its deadline" in r.reason
    assert r.trajectory.mode[-1] == "violated" and v.satisfied is False
    (fail,) = [c for c in v.conjuncts if not c.satisfied]
    assert "A" in fail.text


def test_guard_true_on_entry_fires_at_once():
    w = dataclasses.replace(
        # the second visit's window starts after the first's ends, so that one visit cannot serve both
        # (plan/merge.py), and its release has passed when the first hold ends: it fires on entry
        api.load_world(SPECS / "fig2.yaml"),
        formula_text="F[0, 5] G[0, 4] A & F[5.5, 9] G[0, 1] A",
    )
    _, r, v = run_world(w)
    names = [m.name for m in r.modes]
    assert names[:4] == ["reach:A", "task:A", "reach:A#2", "task:A#2"]
    second = r.modes[2]
    assert second.end - second.start < 1e-6  # already inside A: (near) zero dwell
    assert v.satisfied


RANDOM_WORLDS = 200
CHUNK = 25


@pytest.mark.parametrize("first", range(0, RANDOM_WORLDS, CHUNK))
def test_random_sphere_worlds_satisfy_37_shaped_specs(first):
    """Props. 2, 4, 5: in a sphere world with separation, the (37)-shaped plan always succeeds.

    200 seeded worlds (tests/worlds.py); a failure is a bug to find, not a case to skip.
    """
    from worlds import random_sphere_world

    failures = []
    for seed in range(first, first + CHUNK):
        w = random_sphere_world(seed)
        _, r, v = run_world(w)
        if not (r.outcome == "done" and v.satisfied and v.robustness > 0 and r.min_clearance > 0):
            failures.append((seed, r.outcome, r.reason, v.robustness, r.min_clearance))
    assert failures == []


@pytest.mark.parametrize("n", [3, 4])
def test_random_worlds_in_higher_dimensions(n):
    """Any n ≥ 2: the fixed normals of eq. (29) in n > 2 and the n-D circle task."""
    from worlds import random_sphere_world

    for seed in range(8):
        w = random_sphere_world(seed, n=n)
        _, r, v = run_world(w)
        assert r.trajectory.dimension == n
        assert r.outcome == "done" and v.satisfied and v.robustness > 0 and r.min_clearance > 0, (
            seed,
            r.reason,
        )


def test_a_long_converge_task_at_its_centre_is_not_a_stall():
    """RK45's first-step probe evaluates the field at the end of a mode's span at once (the robot at
    B's centre: the field is almost zero, the first step huge): progress is measured on the earliest
    time evaluated in each window of the watchdog, so the 31 s task that follows is no stall (it was,
    at its end, in every engine; a repeated-regions mission of the planner study)."""
    from mitlnav.control.batch import simulate_batch

    w = world_from_mapping(
        {
            "workspace": {"radius": 12.0},
            "start": [7.679, 6.326, 0.97],
            "regions": {
                "A": {
                    "center": [-4.994, -0.764, -3.055],
                    "radius": 1.438,
                    "task": {"converge": {"gain": 0.9}},
                },
                "B": {
                    "center": [1.17, -3.635, 1.703],
                    "radius": 1.227,
                    "task": {"converge": {"gain": 0.9428}},
                },
                "C": {"center": [2.739, 6.596, -4.242], "radius": 1.11},
            },
            "obstacles": {
                "O1": {"center": [4.188, 0.441, 7.272], "radius": 1.108},
                "O2": {"center": [7.1, 2.666, 2.869], "radius": 1.295},
                "O3": {"center": [0.308, -1.522, -2.647], "radius": 1.064},
            },
            "formula": "!B U[0, 22.45] G[0, 1.64] A & !C U[0, 34.54] G[0, 2.47] B & G[57.91, 60.32] B"
            " & F[0, 47.46] A & !C U[0, 62.32] G[0, 1.11] B",
        }
    )
    p = api.plan(api.spec_of_world(w), w)
    ref = api.run(p, w, engine="reference")
    assert ref.outcome == "done", ref.reason
    assert api.check(p.spec, ref.trajectory, w).satisfied is True
    (run,) = simulate_batch(p.automaton, w, np.array([w.start]), t_final=api.simulation_horizon(p))
    assert run.outcome == "done" and run.events.keys() == ref.events.keys()
    assert max(abs(run.events[k] - v) for k, v in ref.events.items()) < 1e-6
