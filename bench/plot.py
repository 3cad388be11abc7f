"""bench/out/times.png: solve times per robot, ours against the peers, and the scaling curves."""

from __future__ import annotations

import os

from report import COLORS, PEER_ORDER


def plot(out_dir, cells, scal) -> str:
    """Box plots of solve times per peer (tracking, far) and the scaling curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots_n = len({c["robot"] for c in cells}) or 1
    fig, axes = plt.subplots(2, 2, figsize=(max(16, 0.9 * robots_n + 6), 12))
    axes = axes.ravel()
    for ax, wl in zip(axes[:3], ("tracking", "stateless", "far")):
        sub = [c for c in cells if c["workload"] == wl and c.get("times_us")]
        robots = list(dict.fromkeys(c["robot"] for c in sub))
        peers = [p for p in PEER_ORDER if any(c["peer"] == p for c in sub)]
        width = 0.8 / max(len(peers), 1)
        for j, p in enumerate(peers):
            data = {c["robot"]: c["times_us"] for c in sub if c["peer"] == p}
            pos = [i + (j - (len(peers) - 1) / 2) * width for i, r in enumerate(robots)
                   if r in data]
            bp = ax.boxplot([data[r] for r in robots if r in data], positions=pos,
                            widths=width * 0.9, whis=(5, 95), showfliers=False,
                            patch_artist=True, medianprops={"color": "black"})
            for box in bp["boxes"]:
                box.set_facecolor(COLORS[p])
            ax.plot([], [], color=COLORS[p], lw=8, label=p)
        ax.set_xticks(range(len(robots)), robots, rotation=45, ha="right", fontsize="small")
        ax.set_yscale("log")
        ax.set_ylabel("time per solve [µs] (box 25-75 %, whiskers 5-95 %)")
        ax.set_title({"tracking": "tracking, 1 mm paths (ours: Tracker)",
                      "stateless": "stateless tracking (ours: solve(T, q_previous))",
                      "far": "far targets from mid-limits"}[wl])
        ax.legend(loc="upper left", fontsize="small")
    ax = axes[3]
    for p in PEER_ORDER:
        pts = sorted((s["n_joints"], s["median_us"]) for s in scal
                     if s["peer"] == p and s.get("median_us"))
        if pts:
            ax.plot(*zip(*pts), "o-", color=COLORS[p], label=f"{p}: per pose")
    pts = sorted((s["n_joints"], s["median_us_per_iteration"]) for s in scal
                 if s["peer"] == "ours" and s.get("median_us_per_iteration"))
    if pts:
        ax.plot(*zip(*pts), "s--", color=COLORS["ours"], label="ours: per iteration")
    ax.set_yscale("log")
    ax.set_xlabel("joints n (snake chains)")
    ax.set_ylabel("median time [µs]")
    ax.set_title("scaling (tracking workload)")
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out_dir, "times.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
