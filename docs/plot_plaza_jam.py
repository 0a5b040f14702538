"""Where the plaza's agents stand at the end of recorded runs (red: moved under 0.1 m in the
last second), from `trajectories.txt` alone; one panel per run, side by side.

    agewalk scenario plaza --agents 1000 --seconds 180 --no-detour --record out/straight
    agewalk scenario plaza --agents 1000 --seconds 180 --record out/round
    python3 docs/plot_plaza_jam.py "out/straight:walking into those standing" \
        "out/round:routing round them" docs/plaza_jam.png

Each run is `DIR` or `DIR:TITLE`; the last argument is the image.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

runs, out = sys.argv[1:-1], sys.argv[-1]
fig, axes = plt.subplots(1, len(runs), figsize=(6.4 * len(runs), 6.4), squeeze=False)
for ax, run in zip(axes[0], runs):
    folder, _, title = run.partition(":")
    path = folder + "/trajectories.txt"
    a = np.loadtxt(path, comments="#")
    fps = 60.0
    for line in open(path):
        if line.startswith("# framerate:"):
            fps = float(line.split(":")[1])
    frames = int(a[:, 1].max()) + 1
    n = int(a[:, 0].max()) + 1
    p = np.full((n, frames, 2), np.nan)
    p[a[:, 0].astype(int), a[:, 1].astype(int)] = a[:, 2:4]
    last, back = frames - 1, int(round(fps))
    moved = np.linalg.norm(p[:, last] - p[:, last - back], axis=1)
    standing = moved < 0.1
    ax.scatter(*p[~standing, last].T, s=4, c="tab:blue", label="walking")
    ax.scatter(*p[standing, last].T, s=4, c="tab:red", label=f"standing ({standing.sum()})")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    heading = f"{n} agents at {last / fps:.0f} s"
    ax.set_title(f"{title}: {heading}" if title else heading)
    ax.legend(loc="upper right")
fig.savefig(out, dpi=80, bbox_inches="tight")
