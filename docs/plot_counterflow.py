"""Draws docs/counterflow.png: the counterflow scenario (two groups of 20 through a 10 x 2 m
corridor from opposite ends), the agents' bodies at four moments, from the trajectories the
run records: the streams form lanes, each keeping to its right.

Run from the repository root after `cargo build --release --no-default-features --features cli`:

    python3 docs/plot_counterflow.py [path/to/agewalk] [seed]

It runs `agewalk scenario counterflow --seed S --record DIR` (a few seconds) and reads
DIR/trajectories.txt (id, frame, x, y, z; x, y = Bevy X, Z). Needs matplotlib and numpy.
"""

import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MOMENTS_S = [4, 8, 12, 18]
RADIUS_M = 0.17


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/agewalk"
    seed = sys.argv[2] if len(sys.argv) > 2 else "1"
    with tempfile.TemporaryDirectory() as out:
        subprocess.run(
            [binary, "scenario", "counterflow", "--seed", seed, "--record", out],
            check=False,
            capture_output=True,
        )
        with open(os.path.join(out, "trajectories.txt")) as f:
            fps = float(f.readline().split(":")[1])
        d = np.loadtxt(os.path.join(out, "trajectories.txt"))
    fig, axes = plt.subplots(len(MOMENTS_S), 1, figsize=(9, 2.1 * len(MOMENTS_S)))
    for ax, t in zip(axes, MOMENTS_S):
        frame = int(t * fps)
        now = d[d[:, 1] == frame]
        before = {int(r[0]): r for r in d[d[:, 1] == frame - int(fps / 4)]}
        for r in now:
            i = int(r[0])
            colour = "tab:red" if i < 20 else "tab:blue"
            ax.add_patch(plt.Circle((r[2], r[3]), RADIUS_M, color=colour, alpha=0.7))
            if i in before:
                v = (r[2:4] - before[i][2:4]) * 4.0  # m/s
                ax.arrow(r[2], r[3], v[0] * 0.4, v[1] * 0.4, head_width=0.06, color="k")
        for y in (-1.0, 1.0):
            ax.plot([0, 10], [y, y], "k", lw=2)
        for x in (0.0, 10.0):
            ax.plot([x, x], [1, 4], "k", lw=2)
            ax.plot([x, x], [-4, -1], "k", lw=2)
        ax.set_xlim(-3, 13)
        ax.set_ylim(-2.2, 2.2)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t} s", fontsize=10)
        ax.set_ylabel("y (m)")
    axes[-1].set_xlabel("x (m): red walks +x, blue walks −x; arrows: velocity × 0.4 s")
    fig.suptitle(f"agewalk counterflow, seed {seed}: lanes, each stream on its right", fontsize=11)
    fig.tight_layout()
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "counterflow.png")
    fig.savefig(path, dpi=80)
    print(path)


if __name__ == "__main__":
    main()
