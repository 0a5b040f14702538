"""Draws docs/fundamental_diagram.png: the ring scenario's speed over free speed at each
density, beside Weidmann's (1993) curve divided by its v0.

Run from the repository root after `cargo build --release --no-default-features --features cli`:

    python3 docs/plot_fundamental_diagram.py [path/to/agewalk]

It runs `agewalk scenario ring --density D` for each density (about a minute in all) and reads
the line `speed ratio: X` each prints. Needs matplotlib.
"""

import math
import os
import re
import subprocess
import sys

DENSITIES = [0.5, 1.0, 2.0, 3.0, 4.0]
GAMMA, RHO_MAX = 1.913, 5.4  # Weidmann 1993


def weidmann(rho):
    return 1.0 - math.exp(-GAMMA * (1.0 / rho - 1.0 / RHO_MAX))


def ring_ratio(binary, density):
    out = subprocess.run(
        [binary, "scenario", "ring", "--density", str(density)],
        capture_output=True,
        text=True,
    ).stdout
    m = re.search(r"^speed ratio: ([0-9.]+)", out, re.M)
    if not m:
        sys.exit(f"no 'speed ratio' line for density {density}:\n{out}")
    return float(m.group(1))


def main():
    target = os.environ.get("CARGO_TARGET_DIR", "target")
    binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(target, "release", "agewalk")
    ratios = [ring_ratio(binary, d) for d in DENSITIES]
    for d, r in zip(DENSITIES, ratios):
        print(f"{d:.1f} /m²: {r:.3f} (Weidmann {weidmann(d):.3f})")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rho = [0.2 + 0.01 * k for k in range(int((RHO_MAX - 0.2) / 0.01))]
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    ax.plot(rho, [weidmann(r) for r in rho], color="0.3", label="Weidmann 1993, v / v₀")
    ax.fill_between(
        rho,
        [0.85 * weidmann(r) for r in rho],
        [1.15 * weidmann(r) for r in rho],
        color="0.85",
        label="± 15 %",
    )
    ax.plot(DENSITIES, ratios, "o-", color="tab:red", label="agewalk ring, v / v_free")
    ax.set_xlabel("density (persons / m²)")
    ax.set_ylabel("speed / free speed")
    ax.set_xlim(0, RHO_MAX)
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("Fundamental diagram: ring 10–14 m, agents of 25, last 30 of 50 s")
    fig.tight_layout()
    fig.savefig("docs/fundamental_diagram.png")


if __name__ == "__main__":
    main()
