"""`coordinator export` read by OMPL's own tools (issue 22).

OMPL's Python package (`pip install ompl`, 2.0 and later) ships the benchmark
reader, `ompl.tools.readBenchmarkLog`, and the `ompl_benchmark_statistics`
script built on it. These tests export an output folder of the thesis sweep,
let OMPL's script turn the logs into a database, and check:
- the script reads every log without a warning, and its database holds one
  experiment per start, one planner per method and configuration, one run
  per seed, and RRT*'s progress rows;
- `--ompl-db`, written by hapf without OMPL, equals that database: the same
  tables, columns, views and rows;
- its runs are runs.csv's rows, row for row;
- a log of OMPL's own Benchmark loads into the same database beside ours.

The folder: $HAPF_EXPORT_DIR, else results/thesis (CI's first step makes
it), else `coordinator plan experiments/thesis.toml` into a scratch folder.
"""

import csv
import math
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
COORDINATOR = Path(os.environ.get("HAPF_COORDINATOR", ROOT / "target" / "release" / "coordinator"))
STARTS = 4  # experiments/thesis.toml: four starts, one cost configuration
SEEDS = 3


def run(args, **kw):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, **kw)
    assert r.returncode == 0, f"{args} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    return r


@pytest.fixture(scope="session")
def results(tmp_path_factory):
    if "HAPF_EXPORT_DIR" in os.environ:
        return Path(os.environ["HAPF_EXPORT_DIR"])
    if (ROOT / "results" / "thesis" / "runs.csv").is_file():
        return ROOT / "results" / "thesis"
    out = tmp_path_factory.mktemp("thesis") / "results"
    run([COORDINATOR, "plan", ROOT / "experiments" / "thesis.toml", "--out", out])
    return out


@pytest.fixture(scope="session")
def exported(results, tmp_path_factory):
    """The logs and --ompl-db of `results`, in a folder whose path has spaces,
    and the database OMPL's script makes from those logs."""
    base = tmp_path_factory.mktemp("export") / "a folder with spaces"
    logs, ours, theirs = base / "ompl logs", base / "hapf.db", base / "ompl.db"
    run([COORDINATOR, "export", results, "--ompl-log", logs, "--ompl-db", ours])
    files = sorted(logs.glob("*.log"))
    script = Path(sys.executable).with_name("ompl_benchmark_statistics")
    r = run([sys.executable, "-W", "error", script, *files, "-d", theirs])
    return {"logs": files, "ours": ours, "theirs": theirs, "script": r, "results": results}


def dump(path):
    """Everything a database holds: sqlite_master, and every table's rows
    (by rowid) with each value's storage class, and every view's rows."""
    c = sqlite3.connect(path)
    master = sorted(c.execute("SELECT type, name, tbl_name, sql FROM sqlite_master"))
    tables = {}
    for kind, name, _, _ in master:
        if kind == "table":
            cols = [r[1] for r in c.execute(f'PRAGMA table_info("{name}")')]
            select = ", ".join(f'"{x}", typeof("{x}")' for x in cols)
            tables[name] = (cols, c.execute(f'SELECT {select} FROM "{name}" ORDER BY rowid').fetchall())
    views = {n: c.execute(f'SELECT * FROM "{n}"').fetchall() for k, n, _, _ in master if k == "view"}
    c.close()
    return master, tables, views


def same_value(a, b):
    """Equal, or two floats within 2 ulp: OMPL's script binds each value's
    text and SQLite converts it, and SQLite before 3.43 or so can miss the
    nearest double by an ulp (0.001826204 -> 0.0018262040000000001 in 3.40);
    hapf binds the number, correctly rounded."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or abs(a - b) <= 2 * math.ulp(max(abs(a), abs(b)))
    return a == b and type(a) is type(b)


def test_ompls_script_reads_the_logs_without_a_warning(exported):
    r = exported["script"]
    assert r.stderr == "", r.stderr
    assert "Ignoring" not in r.stdout and "warn" not in r.stdout.lower(), r.stdout
    assert r.stdout.count("Processing ") == len(exported["logs"]) == STARTS


def methods_and_seeds(results):
    """The methods of runs.csv, in order, and how many seeds each ran
    (one for a method without a seed: ceiling, optimal)."""
    seeds = {}
    with open(results / "runs.csv", newline="") as f:
        for r in csv.DictReader(f):
            seeds.setdefault(r["method"], set()).add(r["seed"])
    return {m: len(s) for m, s in seeds.items()}


def of_method(name, m):
    return name == f"hapf_{m}" or name.startswith(f"hapf_{m}_")


def test_ompls_database_holds_the_thesis_sweep(exported, results):
    c = sqlite3.connect(exported["theirs"])
    assert c.execute("SELECT COUNT(*) FROM experiments").fetchone()[0] == STARTS
    per_planner = c.execute(
        """SELECT p.name, e.id, COUNT(*) FROM runs r JOIN plannerConfigs p ON p.id = r.plannerid
           JOIN experiments e ON e.id = r.experimentid GROUP BY p.id, e.id"""
    ).fetchall()
    names = sorted({n for n, _, _ in per_planner})
    methods = methods_and_seeds(results)
    # One planner per (method, configuration) of runs.csv (thesis.toml runs
    # two ceiling configurations, W = 0 and W > 0), each method at least one.
    with open(results / "runs.csv", newline="") as f:
        configs = {(r["method"], r["config"]) for r in csv.DictReader(f)}
    assert len(names) == len(configs) and all(any(of_method(n, m) for n in names) for m in methods), (names, configs)
    for name, _, runs in per_planner:
        (m,) = [m for m in methods if of_method(name, m)]
        assert runs == methods[m] and methods[m] in (1, SEEDS), (name, runs)
    progress = c.execute(
        """SELECT p.name, COUNT(DISTINCT g.runid), COUNT(*) FROM progress g JOIN runs r ON r.id = g.runid
           JOIN plannerConfigs p ON p.id = r.plannerid GROUP BY p.name"""
    ).fetchall()
    assert len(progress) == 1 and progress[0][0] == "hapf_rrt_star", progress
    assert progress[0][1] == STARTS * SEEDS and progress[0][2] > STARTS * SEEDS, progress
    cols = [r[1] for r in c.execute("PRAGMA table_info(progress)")]
    assert cols == ["runid", "time", "best_cost", "iterations"], cols
    assert c.execute("SELECT COUNT(*) FROM experiments WHERE j_star > 0").fetchone()[0] == STARTS


def test_hapf_database_equals_ompls(exported):
    (m1, t1, v1), (m2, t2, v2) = dump(exported["ours"]), dump(exported["theirs"])
    assert m1 == m2, "the same tables, columns and views, by their SQL"
    assert t1.keys() == t2.keys()
    for name in t1:
        (c1, rows1), (c2, rows2) = t1[name], t2[name]
        assert c1 == c2, name
        assert len(rows1) == len(rows2), name
        for a, b in zip(rows1, rows2):
            assert len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b)), f"{name}:\n{a}\n{b}"
    assert v1.keys() == v2.keys()
    for name in v1:
        assert len(v1[name]) == len(v2[name]) and all(
            all(same_value(x, y) for x, y in zip(a, b)) for a, b in zip(v1[name], v2[name])
        ), name


def number(text):
    """runs.csv's number as the database holds it: NaN and infinities are NULL."""
    x = float(text) if text not in ("",) else math.nan
    return x if math.isfinite(x) else None


def test_runs_equal_runs_csv_row_for_row(exported):
    with open(exported["results"] / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    want = {}
    for r in sorted(rows, key=lambda r: int(r["seed"])):
        key = (int(r["start_index"]), float(r["beta"]), float(r["rho"]), float(r["u_max"]), r["config"], r["method"])
        want.setdefault(key, []).append(
            (number(r["cost"]), number(r["path_length"]), number(r["plan_s"]), int(r["reached"]))
        )
    for db in ("ours", "theirs"):
        c = sqlite3.connect(exported[db])
        got = {}
        for s, b, rho, u, settings, cost, length, time, solved in c.execute(
            """SELECT e.start_index, e.beta, e.rho, e.u_max, p.settings, r.best_cost, r.solution_length, r.time, r.solved
               FROM runs r JOIN experiments e ON e.id = r.experimentid JOIN plannerConfigs p ON p.id = r.plannerid
               ORDER BY r.id"""
        ):
            kv = dict(line.split(" = ", 1) for line in settings.split("\n;") if line)
            got.setdefault((s, b, rho, u, kv["config"], kv["method"]), []).append((cost, length, time, solved))
        assert got.keys() == want.keys(), db
        for key in want:
            for a, b in zip(got[key], want[key]):
                if db == "ours":
                    assert a == b, (db, key, a, b)
                else:
                    assert all(same_value(x, y) for x, y in zip(a, b)), (db, key, a, b)
            assert len(got[key]) == len(want[key]), (db, key)


def test_a_log_of_ompls_own_benchmark_loads_beside_ours(exported, tmp_path, monkeypatch):
    """OMPL's RRT* benchmarked by OMPL itself, and hapf's export, in one
    database: both declare OMPL's `status` enum, so it stays one."""
    monkeypatch.chdir(tmp_path)  # OMPL's Benchmark writes its console log into the working folder
    ob = pytest.importorskip("ompl.base")
    og = pytest.importorskip("ompl.geometric")
    ot = pytest.importorskip("ompl.tools")
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-5)
    bounds.setHigh(5)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: (s[0] + 2) ** 2 + (s[1] - 0.5) ** 2 > 1)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1], goal[0], goal[1] = -4.0, 0.0, 1.0, 1.0
    ss.setStartAndGoalStates(start, goal)
    bench = ot.Benchmark(ss, "ompl_start0")
    bench.addPlanner(og.RRTstar(ss.getSpaceInformation()))
    req = ot.Request()
    req.maxTime, req.runCount, req.displayProgress = 0.1, 2, False
    bench.benchmark(req)
    log = tmp_path / "ompl own.log"
    bench.saveResultsToFile(str(log))
    db = tmp_path / "both.db"
    script = Path(sys.executable).with_name("ompl_benchmark_statistics")
    r = run([sys.executable, "-W", "error", script, *exported["logs"], log, "-d", db])
    assert r.stderr == "", r.stderr
    c = sqlite3.connect(db)
    versions = sorted(v.split()[0] for (v,) in c.execute("SELECT DISTINCT version FROM experiments"))
    assert versions == ["OMPL", "hapf"], versions
    assert c.execute("SELECT COUNT(*) FROM experiments").fetchone()[0] == STARTS + 1
    ompl_enum = [d for (d,) in c.execute("SELECT description FROM enums WHERE name = 'status' ORDER BY value")]
    assert ompl_enum[6] == "Exact solution" and len(ompl_enum) == 10, ompl_enum
    assert c.execute("SELECT COUNT(*) FROM runs WHERE plannerid IN (SELECT id FROM plannerConfigs WHERE name = 'geometric_RRTstar')").fetchone()[0] == 2
