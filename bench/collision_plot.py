"""The plot of ``bench/collisions.py``: success, share in collision and time per solve."""

from __future__ import annotations

import numpy as np

MODES = ("tracik", "tracik_retry", "ours_off", "ours_on")
LABELS = {"tracik": "TRAC-IK", "tracik_retry": "TRAC-IK + retry until coal passes",
          "ours_off": "ours, checking off", "ours_on": "ours, clearance term"}


def plot(rows: dict, path: str) -> None:
    """Three panels over the (arm, scene) cells: success [%], answers in collision [%],
    and the time per solve [ms] (median bar, p95 tick) on a log axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = list(rows)
    x = np.arange(len(cells))
    width = 0.8 / len(MODES)
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for k, mode in enumerate(MODES):
        dx = x - 0.4 + width * (k + 0.5)
        r = [rows[c][mode] for c in cells]
        axes[0].bar(dx, [100 * v["success"] for v in r], width, label=LABELS[mode])
        if mode != "tracik_retry":
            axes[1].bar(dx, [100 * v["in_collision"] for v in r], width)
        else:
            axes[1].bar(dx, [0] * len(r), width)
        axes[2].bar(dx, [v["median_ms"] for v in r], width)
        axes[2].plot(dx, [v["p95_ms"] for v in r], "k_", markersize=8)
    axes[0].set_ylabel("success [%]")
    axes[0].set_ylim(0, 105)
    axes[0].legend(fontsize=8, loc="lower left")
    axes[1].set_ylabel("answers in collision [%]")
    axes[2].set_ylabel("time per solve [ms]\n(median; tick: p95)")
    axes[2].set_yscale("log")
    axes[2].set_xticks(x, [f"{a}\n{s}" for a, s in cells])
    fig.suptitle("Collision-aware IK (bench/collisions.py)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
