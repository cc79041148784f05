"""hapf.plan against `coordinator plan`: for every method, configuration,
seed and start of the sweep, the row equals runs.csv's line cell for cell
(timings aside). A job's rows must not depend on its other starts: hapf.plan
runs one start (RRT*, whose random stream is per start index, keeps the
starts before it), so a method that read the other starts would fail here."""

import math

import numpy as np
import pytest

import hapf
from conftest import SMOKE, comparable


def check_rows(sweep, rows, methods, goals=False):
    seen = set()
    for row in rows:
        if row["method"] not in methods:
            continue
        start = (float(row["start_x"]), float(row["start_y"]))
        goal = (float(row["goal_x"]), float(row["goal_y"])) if goals else None
        got = hapf.plan(sweep, row["method"], start, seed=int(row["seed"]), config=row["config"], goal=goal)
        assert comparable(got.row) == comparable(row), f"{row['method']} {row['config']} seed {row['seed']} start {row['start_index']}"
        assert got.status == row["status"] and got.reached == (row["reached"] == "1")
        assert got.cost == float(row["cost"]) or (math.isnan(got.cost) and row["cost"] == "")
        if row["method"] == "optimal":
            # Fast marching with extrapolation estimates its grid error, |T_h - T_2h| > 0.
            assert got.grid_error == float(row["grid_error"]) and got.grid_error > 0
        seen.add(row["method"])
    assert seen == set(methods), f"rows for every method: {sorted(seen)}"


def test_plan_rows_equal_coordinator_plan_for_every_smoke_method(smoke_plan):
    methods = hapf.Sweep.load(SMOKE).methods
    assert len({r["start_index"] for r in smoke_plan}) > 1, "a start index above 0 is covered (RRT*'s streams)"
    check_rows(SMOKE, smoke_plan, methods)


def test_plan_rows_equal_coordinator_plan_for_ceiling_energy_and_roadmap(beyond):
    sweep, rows = beyond
    check_rows(sweep, rows, ["ceiling", "energy", "roadmap"])


def test_plan_defaults_to_the_first_configuration_and_returns_the_path(smoke_plan):
    sweep = hapf.Sweep.load(SMOKE)
    first = sweep.configs("offline")[0]
    assert first.startswith("g8_"), "the first value of the grid axis comes first"
    start = tuple(sweep.starts[1])
    r = hapf.plan(SMOKE, "offline", start)
    assert r.config == first and r.seed == 0 and r.start_index == 1
    assert r.path.shape[1] == 2 and len(r.path) == len(r.times) > 2
    np.testing.assert_allclose(r.path[0], start)
    assert np.all(np.diff(r.times) > 0), "rollout times increase"
    if r.reached:
        assert np.linalg.norm(r.path[-1] - np.array(sweep.goal)) < 1e-2 + 1e-9
    base = hapf.plan(SMOKE, "rrt_star", start, seed=1)
    assert base.times is None and base.path.shape[1] == 2
    assert base.row["iterations"] == "3000"


def test_a_start_the_sweep_does_not_list_is_planned_as_start_zero():
    r = hapf.plan(SMOKE, "harmonic", (3.0, 3.0))
    assert r.start_index == 0 and r.row["start_x"] == "3" and r.row["start_y"] == "3"
    assert r.status == "ok" and r.min_clearance > 0


def test_plan_rows_equal_coordinator_plan_for_a_sweep_of_queries(queries):
    """Rows of two goals, each goal's job holding two of the four queries:
    hapf.plan of (start, goal) gives the row of that query's index."""
    sweep, rows = queries
    s = hapf.Sweep.load(sweep)
    assert s.queries.shape == (4, 4) and s.goals.shape == (2, 2) and s.starts.shape == (4, 2)
    np.testing.assert_array_equal(s.goals, [[1.0, 1.0], [-3.0, 3.0]])
    assert s.goal == (1.0, 1.0), "the first query's goal"
    assert {r["start_index"] for r in rows} == {"0", "1", "2", "3"}
    for r in rows:
        q = s.queries[int(r["start_index"])]
        assert (float(r["start_x"]), float(r["start_y"]), float(r["goal_x"]), float(r["goal_y"])) == tuple(q), r["start_index"]
    check_rows(sweep, rows, s.methods, goals=True)
    # Start (4, -4) belongs to queries 1 and 2: without `goal`, the first's.
    r = hapf.plan(sweep, "rrt_star", (4.0, -4.0))
    assert r.start_index == 1 and r.row["goal_x"] == "-3"
    with pytest.raises(ValueError, match="is not a goal of"):
        hapf.plan(sweep, "rrt_star", (4.0, -4.0), goal=(2.0, 2.0))
