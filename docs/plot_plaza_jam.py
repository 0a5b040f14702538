"""Where the plaza's agents stand at the end of a recorded run (red: moved under 0.1 m in the
last second), from `trajectories.txt` alone.

    agewalk scenario plaza --agents 1000 --seconds 180 --record out/jam
    python3 docs/plot_plaza_jam.py out/jam docs/plaza_jam.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

folder, out = sys.argv[1], sys.argv[2]
a = np.loadtxt(folder + "/trajectories.txt", comments="#")
fps = 60.0
for line in open(folder + "/trajectories.txt"):
    if line.startswith("# framerate:"):
        fps = float(line.split(":")[1])
frames = int(a[:, 1].max()) + 1
n = int(a[:, 0].max()) + 1
p = np.full((n, frames, 2), np.nan)
p[a[:, 0].astype(int), a[:, 1].astype(int)] = a[:, 2:4]
last, back = frames - 1, int(round(fps))
moved = np.linalg.norm(p[:, last] - p[:, last - back], axis=1)
standing = moved < 0.1
fig, ax = plt.subplots(figsize=(6.4, 6.4))
ax.scatter(*p[~standing, last].T, s=4, c="tab:blue", label="walking")
ax.scatter(*p[standing, last].T, s=4, c="tab:red", label=f"standing ({standing.sum()})")
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_title(f"{n} agents at {last / fps:.0f} s")
ax.legend(loc="upper right")
fig.savefig(out, dpi=80, bbox_inches="tight")
