"""HarmonicMap against `coordinator probe`, to the last digit."""

import subprocess

import numpy as np
import pytest

import hapf
from conftest import EXPERIMENTS

WORKSPACE = EXPERIMENTS / "workspaces" / "thesis_square.toml"


def probe_points():
    """A grid over the thesis square and a bit beyond it (points outside W
    and inside the disks too), plus points 1e-4 m from a disk's edge."""
    xs = np.linspace(-5.5, 5.5, 23)
    grid = np.array([(x, y) for x in xs for y in xs])
    ws = hapf.Workspace.from_toml(WORKSPACE)
    near = []
    for o in ws.obstacles:
        if o["kind"] == "disk":
            (cx, cy), r = o["center"], o["radius"]
            for t in np.linspace(0, 2 * np.pi, 7, endpoint=False):
                near.append((cx + (r + 1e-4) * np.cos(t), cy + (r + 1e-4) * np.sin(t)))
    return np.vstack([grid, np.array(near)])


def run_probe(coordinator, points, tmp_path):
    pts = tmp_path / "points.csv"
    pts.write_text("x,y\n" + "".join(f"{float(x)!r},{float(y)!r}\n" for x, y in points))
    punct = tmp_path / "punctures.csv"
    out = subprocess.run(
        [str(coordinator), "probe", str(WORKSPACE), "--points", str(pts), "--punctures", str(punct)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    lines = out.strip().splitlines()
    assert lines[0] == "x,y,inside,qx,qy,j11,j12,j21,j22"
    rows = [line.split(",") for line in lines[1:]]
    cell = lambda c: float(c) if c != "" else np.nan  # noqa: E731
    table = np.array([[cell(c) for c in r] for r in rows])
    punctures = np.array([[float(c) for c in line.split(",")[1:]] for line in punct.read_text().strip().splitlines()])
    return table, punctures


def test_map_equals_probe_bit_for_bit(coordinator, tmp_path):
    points = probe_points()
    table, punctures = run_probe(coordinator, points, tmp_path)
    m = hapf.HarmonicMap(hapf.Workspace.from_toml(WORKSPACE))
    q, J = m.map(points)
    assert q.shape == (len(points), 2) and J.shape == (len(points), 2, 2)
    inside = table[:, 2] == 1
    assert 0 < inside.sum() < len(points), "the points cover the inside and the outside"
    # Probe prints Rust's shortest round-trip form: parsing it gives the
    # exact f64, so equality here is equality of every digit.
    np.testing.assert_array_equal(table[:, 0:2], points)
    np.testing.assert_array_equal(q[inside], table[inside, 3:5])
    np.testing.assert_array_equal(J[inside].reshape(-1, 4), table[inside, 5:9])
    assert np.isnan(q[~inside]).all() and np.isnan(J[~inside]).all()
    np.testing.assert_array_equal(m.punctures, punctures)
    assert m.punctures.shape == (len(hapf.Workspace.from_toml(WORKSPACE).obstacles), 2)


def test_map_accepts_lists_and_other_dtypes():
    m = hapf.HarmonicMap(hapf.Workspace.from_toml(WORKSPACE))
    a, _ = m.map(np.array([[0.0, 4.0], [4.0, 4.0]], dtype=np.float32))
    b, _ = m.map([[0.0, 4.0], [4.0, 4.0]])
    np.testing.assert_array_equal(a, b)
    assert (np.linalg.norm(b, axis=1) < 1).all(), "q maps W into the unit disk"


def test_clearance_is_signed_distance():
    ws = hapf.Workspace.from_toml(WORKSPACE)
    c = ws.clearance([[0.0, 0.0], [4.9, 0.0], [6.0, 0.0]])
    assert c.shape == (3,)
    assert c[1] == pytest.approx(0.1, abs=1e-12) and c[2] < 0
