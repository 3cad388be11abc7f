"""A study's results: the arrays per target, the results file (npz) and the summary."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FIELDS = ("q", "success", "reason", "iterations", "seed_from", "round", "spin", "score",
          "fk_position_error", "fk_orientation_error")


@dataclass(frozen=True)
class ReachResult:
    """The outcome of a study, row ``i`` for target ``i`` (in the order they were given).

    Attributes:
        T_base_target: ``(k, 4, 4)`` the targets; kind: ``"pose"`` or ``"free_axis"``.
        tool_axis: ``(3,)``; joint_names: ``n`` names.
        q: ``(k, n)`` answers; reached: ``(k,)`` bool (FK-checked); score: ``(k,)`` combined.
        scores: ``{name: (k,)}`` each evaluator's raw value and ``{name}_score``.
        rows: every other per-target array (``FIELDS``: the solver's success and reason,
            iterations, the seeding record ``seed_from``/``round``/``spin``, FK errors).
        T_world_base: ``(4, 4)`` the base placement the study used (identity: as given).
    """

    T_base_target: np.ndarray
    kind: str
    tool_axis: np.ndarray
    joint_names: tuple
    q: np.ndarray
    reached: np.ndarray
    score: np.ndarray
    scores: dict
    rows: dict
    T_world_base: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __len__(self) -> int:
        return len(self.reached)

    @property
    def points(self) -> np.ndarray:
        """``(k, 3)`` target positions in the base frame [m]."""
        return self.T_base_target[:, :3, 3]

    @property
    def reason(self) -> np.ndarray:
        """``(k,)`` ``"reached"`` or why not: the solver's reason, or the FK check's."""
        why = np.where(self.rows["success"], "solver converged but FK check failed",
                       self.rows["reason"])
        return np.where(self.reached, "reached", why).astype(str)

    def save(self, path: str) -> None:
        """Write the results file: an ``.npz`` with every array (``scores`` as
        ``score_<name>``, ``rows`` as ``row_<name>``)."""
        arrays = {"T_base_target": self.T_base_target, "kind": np.array(self.kind),
                  "tool_axis": self.tool_axis, "joint_names": np.array(self.joint_names, str),
                  "q": self.q, "reached": self.reached, "score": self.score,
                  "reason": self.reason, "T_world_base": self.T_world_base}
        arrays.update({f"score_{k}": v for k, v in self.scores.items()})
        arrays.update({f"row_{k}": v for k, v in self.rows.items()})
        np.savez(path, **arrays)

    @classmethod
    def load(cls, path: str) -> "ReachResult":
        """Read a results file written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as z:
            get = {k: z[k] for k in z.files}
        return cls(get["T_base_target"], str(get["kind"]), get["tool_axis"],
                   tuple(get["joint_names"]), get["q"], get["reached"], get["score"],
                   {k[6:]: v for k, v in get.items() if k.startswith("score_")},
                   {k[4:]: v for k, v in get.items() if k.startswith("row_")},
                   get["T_world_base"])


def regions(points: np.ndarray, score: np.ndarray, reached: np.ndarray, cells: int = 4):
    """The study's boxes (``cells`` per axis of the targets' bounding box) with targets:
    ``[(centre (3,), count, reached share, mean score)]``, worst first (mean score, then
    reached share, then the lower box index)."""
    lo, span = points.min(axis=0), np.maximum(np.ptp(points, axis=0), 1e-12)
    idx = np.minimum((cells * (points - lo) / span).astype(int), cells - 1)
    flat = np.ravel_multi_index(idx.T, (cells,) * 3)
    out = []
    for b in np.unique(flat):
        m = flat == b
        out.append((b, points[m].mean(axis=0), int(m.sum()), float(reached[m].mean()),
                    float(score[m].mean())))
    out.sort(key=lambda r: (r[4], r[3], r[0]))
    return [r[1:] for r in out]


def summary(result: ReachResult, worst: int = 3) -> str:
    """The printed summary: reached share, the score's distribution, the worst regions."""
    k, r = len(result), int(result.reached.sum())
    s = result.score
    q = np.quantile(s, [0.0, 0.1, 0.5, 0.9, 1.0])
    hist, edges = np.histogram(s, bins=5, range=(0.0, 1.0))
    lines = [f"reached {r} of {k} targets ({100.0 * r / k:.1f} %)",
             "score (0 unreached, 1 best): min {:.3f}  p10 {:.3f}  median {:.3f}  p90 {:.3f}"
             "  max {:.3f}".format(*q),
             "score histogram: " + "  ".join(f"[{a:.1f},{b:.1f}{']' if b == 1 else ')'} {h}"
                                             for a, b, h in zip(edges[:-1], edges[1:], hist))]
    for name in sorted(result.scores):
        if not name.endswith("_score") and name != "reached":
            v = result.scores[name][result.reached]
            if len(v):
                lines.append(f"{name} over reached targets: min {v.min():.4g}  median "
                             f"{np.median(v):.4g}  max {v.max():.4g}")
    lines.append("worst regions (box centre in the base frame [m], targets, reached, mean "
                 "score):")
    for centre, count, share, mean in regions(result.points, s, result.reached)[:worst]:
        lines.append(f"  ({centre[0]:+.3f}, {centre[1]:+.3f}, {centre[2]:+.3f})  {count:5d}  "
                     f"{100 * share:5.1f} %  {mean:.3f}")
    why = [w for w in result.reason if w != "reached"]
    if why:
        kinds, counts = np.unique([w.split(":")[0] for w in why], return_counts=True)
        lines.append("unreached: " + ", ".join(f"{c} {w}" for w, c in zip(kinds, counts)))
    return "\n".join(lines)
