"""hapf.run (the service, with `python -m hapf.worker` workers) and
hapf.read_results on the smoke sweep: the rows equal `coordinator plan`'s,
and the DataFrames have the right dtypes."""

import pandas as pd
import pytest

import hapf
from conftest import SMOKE, comparable, read_rows


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "smoke"
    summary = hapf.run(SMOKE, out, workers=2)
    return out, summary


def test_run_with_python_workers_equals_plan(smoke_run, smoke_plan):
    out, summary = smoke_run
    rows = read_rows(out / "runs.csv")
    assert summary["rows_ok"] + summary["rows_failed"] + summary["rows_timeout"] == len(rows) == len(smoke_plan)
    assert summary["worker_deaths"] == 0 and summary["workers"] == 2
    assert [comparable(r) for r in rows] == [comparable(r) for r in smoke_plan]


def test_read_results_types_every_column(smoke_run):
    out, _ = smoke_run
    runs, summary = hapf.read_results(out)
    assert list(runs.columns) == hapf.RUN_COLUMNS
    assert list(summary.columns) == hapf.SUMMARY_COLUMNS
    assert len(runs) == len(read_rows(out / "runs.csv"))
    assert runs["reached"].dtype == bool and runs["reached"].any()
    for c in ["method", "status", "config", "workspace", "job"]:
        assert isinstance(runs[c].dtype, pd.CategoricalDtype), c
    assert list(runs["method"].cat.categories[: len(hapf.METHODS)]) == hapf.METHODS
    for c in ["cost", "cost_native", "plan_s", "overlap", "min_clearance"]:
        assert runs[c].dtype == "float64", c
    for c in ["seed", "start_index", "iterations"]:
        assert runs[c].dtype == "int64", c
    assert str(runs["grid"].dtype) == "Int64" and str(runs["milestones"].dtype) == "Int64"
    assert runs.loc[runs["method"] == "prm_star", "milestones"].notna().all()
    assert runs.loc[runs["method"] == "rrt_star", "grid"].isna().all()
    assert runs.loc[runs["method"] == "offline", "grid"].notna().all()
    assert runs.loc[runs["method"] == "rrt_star", "overlap"].isna().all(), "empty cells are NaN"
    assert summary["success_rate"].dtype == "float64" and summary["n"].dtype == "int64"
    assert isinstance(summary["method"].dtype, pd.CategoricalDtype)
    # The typed frame holds the same numbers as the text.
    text = read_rows(out / "runs.csv")
    assert [float(r["cost"]) if r["cost"] else None for r in text] == [None if pd.isna(x) else x for x in runs["cost"]]


def test_read_results_refuses_a_torn_runs_csv(smoke_run, tmp_path):
    out, _ = smoke_run
    bad = tmp_path / "bad"
    bad.mkdir()
    lines = (out / "runs.csv").read_text().splitlines()
    (bad / "runs.csv").write_text("\n".join(lines[:3] + [lines[3][: len(lines[3]) // 2]]) + "\n")
    (bad / "summary.csv").write_text((out / "summary.csv").read_text())
    with pytest.raises(ValueError, match="runs.csv"):
        hapf.read_results(bad)
    with pytest.raises(OSError):
        hapf.read_results(tmp_path / "nothing")
