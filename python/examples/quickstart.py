"""Quickstart: train `ceiling` on the thesis sweep, draw its field and three
paths, and print their costs.

    pip install ./python matplotlib
    python python/examples/quickstart.py [OUT.png]

`ceiling` steers the safe harmonic controller u = P(p) k (every gain
k_i > 0) by the exact fast-marching critic T (DESIGN.md section 13). The
figure shows the workspace, T as filled contours, the normalised field as
arrows, and the closed-loop paths from three of the thesis's starts.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hapf  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SWEEP = ROOT / "experiments" / "thesis.toml"


def draw_workspace(ax, ws):
    b = np.vstack([ws.boundary, ws.boundary[:1]])
    ax.plot(b[:, 0], b[:, 1], color="black", lw=1.5)
    for o in ws.obstacles:
        if o["kind"] == "disk":
            ax.add_patch(plt.Circle(o["center"], o["radius"], color="0.35", zorder=3))
        else:
            ax.add_patch(plt.Polygon(o["vertices"], color="0.35", zorder=3))


def main(out: Path) -> None:
    sweep = hapf.Sweep.load(SWEEP)
    policy = hapf.Policy.train(SWEEP, "ceiling")
    print(f"trained {policy} in {policy.train_s:.2f} s")
    ws = sweep.workspace
    x0, y0, x1, y1 = ws.bbox

    # The critic T on a fine grid, the field on a coarse one.
    xs, ys = np.linspace(x0 + 0.01, x1 - 0.01, 201), np.linspace(y0 + 0.01, y1 - 0.01, 201)
    gx, gy = np.meshgrid(xs, ys)
    value = policy.value(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    ax_, ay_ = np.meshgrid(np.linspace(x0 + 0.25, x1 - 0.25, 25), np.linspace(y0 + 0.25, y1 - 0.25, 25))
    arrows = np.column_stack([ax_.ravel(), ay_.ravel()])
    u = policy.velocity(arrows)
    speed = np.linalg.norm(u, axis=1, keepdims=True)
    unit = np.divide(u, speed, out=np.full_like(u, np.nan), where=speed > 0)

    fig, ax = plt.subplots(figsize=(7, 6.4))
    cs = ax.contourf(gx, gy, value, levels=30, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="T(p): the optimal cost-to-go")
    ax.quiver(arrows[:, 0], arrows[:, 1], unit[:, 0], unit[:, 1], color="white", alpha=0.8, scale=35, width=0.003, zorder=2)
    draw_workspace(ax, ws)
    colours = ["tab:red", "tab:orange", "tab:pink"]
    for start, colour in zip(sweep.starts[:3], colours):
        r = policy.rollout(start)
        ref = hapf.plan(SWEEP, "optimal", start)
        gap = r.cost / ref.cost_native - 1
        print(f"start ({start[0]:g}, {start[1]:g}): cost {r.cost:.3f}, J* {ref.cost_native:.3f} (gap {100 * gap:.2f}%), reached {r.reached}, {len(r.path)} points, planned in {1e3 * r.plan_s:.1f} ms")
        ax.plot(r.path[:, 0], r.path[:, 1], color=colour, lw=2.2, zorder=4, label=f"from ({start[0]:g}, {start[1]:g}): J = {r.cost:.2f}")
        ax.plot(*start, "o", color=colour, ms=7, zorder=5)
    ax.plot(*sweep.goal, "*", color="yellow", mec="black", ms=16, zorder=6, label="goal")
    ax.set_xlim(x0 - 0.2, x1 + 0.2)
    ax.set_ylim(y0 - 0.2, y1 + 0.2)
    ax.set_aspect("equal")
    ax.set_title("hapf `ceiling` on the thesis square: critic T, field and paths")
    ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("quickstart.png"))
