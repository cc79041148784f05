"""Bad input raises ValueError with the message the command line prints
(after `error: `), I/O raises OSError, and nothing is written. The cases
are the repository's bad-input corpus (tests/bad_inputs/), run through
`coordinator` and through the bindings side by side."""

import os
import shutil
import subprocess

import numpy as np
import pytest

import hapf
from conftest import ROOT, SMOKE

CORPUS = ROOT / "tests" / "bad_inputs"


def args_of(case):
    """The `args = [...]` line of a case.toml (tomllib is 3.11+)."""
    for line in (case / "case.toml").read_text().splitlines():
        if line.startswith("args"):
            return eval(line.split("=", 1)[1])  # a TOML array of strings is a Python list
    raise AssertionError(f"{case}: no args")


def sweep_cases():
    """Cases whose command is `plan`/`run SWEEP --out out` and that fail on
    the sweep or its workspace (not on the output folder or the options)."""
    out = []
    for case in sorted(CORPUS.iterdir()):
        a = args_of(case)
        if a[0] in ("plan", "run") and a[2:4] == ["--out", "out"] and (case.name.startswith(("sweep_", "ws_")) or "memory" in case.name or case.name in ("run_unknown_method", "run_nan_gamma")):
            out.append(case.name)
    return out


def cli_message(coordinator, case_dir, args):
    p = subprocess.run([str(coordinator), *args], cwd=case_dir, capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    # The message may span lines (a memory refusal lists its jobs).
    return p.stderr[p.stderr.index("error: ") + len("error: "):].rstrip("\n")


@pytest.mark.parametrize("name", sweep_cases())
def test_bad_sweep_raises_the_cli_message(coordinator, tmp_path, name):
    case = tmp_path / name
    shutil.copytree(CORPUS / name, case)
    (case / "case.toml").unlink()
    args = args_of(CORPUS / name)
    want = cli_message(coordinator, case, ["plan", args[1], "--out", "out"])
    before = sorted(p.name for p in case.rglob("*"))
    cwd = os.getcwd()
    os.chdir(case)
    try:
        with pytest.raises((ValueError, OSError)) as e:
            # A sweep that loads but has a job over its memory limit is refused
            # whole, whichever method is planned (as `coordinator plan` refuses it).
            sweep = hapf.Sweep.load(args[1])
            hapf.plan(args[1], sweep.methods[0], tuple(sweep.starts[0]))
    finally:
        os.chdir(cwd)
    assert str(e.value) == want
    assert isinstance(e.value, OSError) == ("cannot read" in want), f"{type(e.value).__name__}: {want}"
    assert sorted(p.name for p in case.rglob("*")) == before, "nothing written"


def test_bad_workspace_raises_the_probe_message(coordinator, tmp_path):
    case = tmp_path / "ws"
    shutil.copytree(CORPUS / "probe_bad_workspace", case)
    want = cli_message(coordinator, case, ["probe", "workspace.toml", "--points", "points.csv"])
    with pytest.raises(ValueError) as e:
        hapf.Workspace.from_toml(case / "workspace.toml")
    assert str(e.value) == want.replace("workspace.toml", str(case / "workspace.toml"))


def test_bad_arguments_raise_value_error():
    start = tuple(hapf.Sweep.load(SMOKE).starts[0])
    with pytest.raises(ValueError, match="unknown method `astar`; known: harmonic"):
        hapf.plan(SMOKE, "astar", start)
    with pytest.raises(ValueError, match="`g9` is not a configuration of offline"):
        hapf.plan(SMOKE, "offline", start, config="g9")
    with pytest.raises(ValueError, match=r"start: \[-2.0, 0.5\] is not in the free space of workspace `thesis-square`"):
        hapf.plan(SMOKE, "harmonic", (-2.0, 0.5))
    with pytest.raises(ValueError, match="start: must be finite"):
        hapf.plan(SMOKE, "harmonic", (float("nan"), 0.0))
    with pytest.raises(ValueError, match="expected a point"):
        hapf.plan(SMOKE, "harmonic", (1.0, 2.0, 3.0))
    m = hapf.HarmonicMap(hapf.Sweep.load(SMOKE).workspace)
    with pytest.raises(ValueError, match=r"expected an array of shape \(N, 2\), got shape \(4, 3\)"):
        m.map(np.zeros((4, 3)))
    with pytest.raises(OSError, match="cannot read"):
        hapf.Workspace.from_toml("/nonexistent/ws.toml")


def test_run_refuses_bad_input_before_writing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(ValueError, match="--workers: must be at least 1"):
        hapf.run(SMOKE, out, workers=0)
    assert not out.exists()
