"""The heat map: a PNG of the targets coloured by score, over the chain's reach envelope."""

from __future__ import annotations

import numpy as np

ENVELOPE_SAMPLES = 4000  # seeded joint samples whose tip positions draw the envelope


def envelope(chain, samples: int = ENVELOPE_SAMPLES) -> np.ndarray:
    """``(samples, 3)`` tip positions [m] of seeded random joints within the limits."""
    lo, hi = chain.finite_box()
    q = np.random.default_rng(0).uniform(lo, hi, (samples, chain.n))
    return chain.fk_batch(q)[:, :3, 3]


def heat_map(result, chain, path: str, title: str = "") -> str:
    """Write the heat map of ``result`` (a ``ReachResult``) to ``path`` (PNG).

    Two views in the base frame, from above (x, y) and from the side (x, z): the reach
    envelope (tip positions of random joints, grey; the chain's reach bound around its
    first joint, dashed), reached targets coloured by combined score, unreached as red x.

    Returns:
        ``path``.
    """
    from matplotlib.figure import Figure  # no pyplot: the caller's backend is left alone
    from matplotlib.patches import Circle

    # everything in the nominal frame when the study was run at another base placement
    T = result.T_world_base
    P = result.points @ T[:3, :3].T + T[:3, 3]
    E = envelope(chain) @ T[:3, :3].T + T[:3, 3]
    centre = T[:3, :3] @ chain.first_joint_origin() + T[:3, 3]
    reach = chain.reach()
    fig = Figure(figsize=(11, 5), layout="constrained")
    axes = fig.subplots(1, 2)
    ok = result.reached
    for ax, (i, j, name) in zip(axes, ((0, 1, "top (x, y)"), (0, 2, "side (x, z)"))):
        ax.scatter(E[:, i], E[:, j], s=2, c="0.85", label="reach envelope (FK samples)",
                   rasterized=True)
        if np.isfinite(reach):
            ax.add_patch(Circle((centre[i], centre[j]), reach, fill=False, ls="--",
                                color="0.5", label="reach bound"))
        sc = ax.scatter(P[ok, i], P[ok, j], c=result.score[ok], cmap="viridis", vmin=0,
                        vmax=1, s=12, label="reached")
        ax.scatter(P[~ok, i], P[~ok, j], marker="x", c="red", s=12, label="not reached")
        ax.plot(*T[[i, j], 3], marker="^", c="k", ls="", ms=9, label="base")
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[i] + " [m]")
        ax.set_ylabel("xyz"[j] + " [m]")
        ax.set_title(name)
    axes[0].legend(loc="upper right", fontsize=7)
    fig.colorbar(sc, ax=axes, label="combined score (0 unreached, 1 best)")
    share = 100.0 * ok.mean()
    fig.suptitle(title or f"reach: {int(ok.sum())} of {len(ok)} targets ({share:.1f} %)")
    fig.savefig(path, dpi=110)
    return path
