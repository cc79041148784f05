"""Shared fixtures: the repository, its binaries, and `coordinator plan` runs.

The tests compare the bindings against the real command-line programs, so
they need `target/release/coordinator` (and `worker`) built first
(`cargo build --release`, the README's first set-up command), or
$HAPF_BIN naming the folder that holds them. Without them the tests fail:
they do not skip.
"""

import csv
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"
SMOKE = EXPERIMENTS / "smoke.toml"


def bin_dir() -> Path:
    return Path(os.environ.get("HAPF_BIN", ROOT / "target" / "release"))


@pytest.fixture(scope="session")
def coordinator() -> Path:
    exe = bin_dir() / "coordinator"
    if not exe.is_file():
        pytest.fail(f"{exe} does not exist: run `cargo build --release` first (or set HAPF_BIN)")
    return exe


def read_rows(path: Path):
    """runs.csv as a list of dicts of cell text, as the program wrote them."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def run_plan(coordinator: Path, sweep: Path, out: Path):
    """`coordinator plan SWEEP --out OUT`; returns runs.csv's rows."""
    subprocess.run([str(coordinator), "plan", str(sweep), "--out", str(out)], check=True, capture_output=True, text=True)
    return read_rows(out / "runs.csv")


@pytest.fixture(scope="session")
def smoke_plan(coordinator, tmp_path_factory):
    """runs.csv of `coordinator plan experiments/smoke.toml`."""
    return run_plan(coordinator, SMOKE, tmp_path_factory.mktemp("smoke") / "out")


def smoke_variant(dir: Path, name: str, edit) -> Path:
    """smoke.toml under `name`, with its workspace copied beside it, its
    text passed through `edit` and its grid axis cut to [8]."""
    ws = dir / "workspaces"
    ws.mkdir(parents=True, exist_ok=True)
    shutil.copy(EXPERIMENTS / "workspaces" / "thesis_square.toml", ws / "thesis_square.toml")
    text = edit(SMOKE.read_text().replace('name = "smoke"', f'name = "{name}"')).replace("grid = [8, 10]", "grid = [8]")
    path = dir / f"{name}.toml"
    path.write_text(text)
    return path


def beyond_sweep(dir: Path) -> Path:
    """smoke.toml's problem with the beyond-the-thesis policies `ceiling`,
    `energy` and `roadmap` (which smoke.toml does not run), at a coarse
    critic grid, smoke's [hapf] sizes and 1000 roadmap samples so that the
    sweep stays small."""

    def edit(text):
        text, n = re.subn(r"(?m)^methods = \[.*\]$", 'methods = ["ceiling", "energy", "roadmap"]', text)
        assert n == 1, "smoke.toml has one methods line"
        return text + "\n[ceiling]\nresolution = 0.05\n\n[energy]\niterations = 3\n\n[roadmap]\nsamples = [1000]\n"

    return smoke_variant(dir, "beyond", edit)


def planned(coordinator, tmp_path_factory, name, make):
    """(sweep path, runs.csv rows of `coordinator plan` on it) for the sweep
    `make` writes into a fresh folder."""
    d = tmp_path_factory.mktemp(name)
    sweep = make(d)
    return sweep, run_plan(coordinator, sweep, d / "out")


@pytest.fixture(scope="session")
def beyond(coordinator, tmp_path_factory):
    """(sweep path, runs.csv rows of `coordinator plan` on it)."""
    return planned(coordinator, tmp_path_factory, "beyond", beyond_sweep)


def comparable(row: dict) -> dict:
    """A row without its wall-time columns."""
    import hapf

    return {k: v for k, v in row.items() if k not in hapf.TIMING_COLUMNS and not k.startswith("_")}


def queries_sweep(dir: Path) -> Path:
    """smoke.toml's problem as `queries`: four queries towards two goals,
    interleaved, so that a goal's job holds starts 0 and 2 (or 1 and 3)."""

    def edit(text):
        queries = "queries = [[-4.0, 0.0, 1.0, 1.0], [4.0, -4.0, -3.0, 3.0], [4.0, -4.0, 1.0, 1.0], [0.0, 4.0, -3.0, 3.0]]"
        text, n = re.subn(r"(?m)^goal = .*\nstarts = .*$", queries, text)
        assert n == 1, "smoke.toml has one goal and one starts line, in that order"
        return text

    return smoke_variant(dir, "queries", edit)


@pytest.fixture(scope="session")
def queries(coordinator, tmp_path_factory):
    """(sweep path, runs.csv rows of `coordinator plan` on it)."""
    return planned(coordinator, tmp_path_factory, "queries", queries_sweep)
