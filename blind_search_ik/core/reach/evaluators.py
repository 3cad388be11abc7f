"""The scores of a study, one evaluator each, all in this one place.

An evaluator maps the answers of ``k`` targets to a raw value per target and a score in
``[0, 1]`` (1 best). ``reached`` is checked on the answers' forward kinematics, not on the
solver's flag. The combined score of a target is 0 when it is not reached or, with
``clearance``, when its answer is in collision (below the margin, whatever the weight),
else the weighted mean of the other evaluators' scores (1 with no other weight). Another
evaluator plugs in the same way: a class with ``name``, ``raw(ctx)`` and ``score(raw)``,
added to ``EVALUATORS``. ``clearance`` needs a :class:`ClearanceSpec` (the collision
geometry and the obstacles), which travels with each chunk.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..kinematics import rotation_angle
from .clearance import ClearanceSpec, checker_of

FD_STEP = 1e-6  # central-difference step of the Jacobian [rad or m]
REFERENCE_SAMPLES = 4096  # joint samples of a chain's reference manipulability


@dataclass(frozen=True)
class Context:
    """What an evaluator sees of ``k`` answers.

    Attributes:
        chain: the chain.
        targets: the ``Targets`` (``k`` rows).
        q: ``(k, n)`` the answers [rad or m].
        T_base_tip: ``(k, 4, 4)`` their forward kinematics.
        etol: position tolerance [m]; orientation_tolerance: [rad] (inf: position only).
    """

    chain: object
    targets: object
    q: np.ndarray
    T_base_tip: np.ndarray
    etol: float
    orientation_tolerance: float


def fk_errors(ctx: Context):
    """``(position (k,) [m], orientation (k,) [rad])`` of the tips against the targets: the
    whole rotation for ``pose`` targets, the angle between the tool axes for ``free_axis``."""
    T, tip = ctx.targets.T_base_target, ctx.T_base_tip
    p = np.linalg.norm(tip[:, :3, 3] - T[:, :3, 3], axis=1)
    if ctx.targets.kind == "free_axis":
        a = ctx.targets.tool_axis
        cos = np.einsum("ki,ki->k", tip[:, :3, :3] @ a, T[:, :3, :3] @ a)
        return p, np.arccos(np.clip(cos, -1.0, 1.0))
    return p, rotation_angle(np.swapaxes(tip[:, :3, :3], 1, 2) @ T[:, :3, :3])


class Reached:
    """1 where the answer's FK meets the target within the tolerances, else 0."""

    name = "reached"

    def raw(self, ctx: Context) -> np.ndarray:
        p, o = fk_errors(ctx)
        return ((p <= ctx.etol) & (o <= ctx.orientation_tolerance)).astype(float)

    def score(self, raw: np.ndarray) -> np.ndarray:
        return raw


def jacobian(chain, q) -> np.ndarray:
    """``(k, 6, n)`` geometric Jacobians (linear rows first, base frame) by central
    differences of the forward kinematics.

    Args:
        chain: the chain; q: ``(k, n)`` joints.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    k, n = q.shape
    dq = FD_STEP * np.eye(n)
    plus = chain.fk_batch((q[:, None, :] + dq).reshape(-1, n)).reshape(k, n, 4, 4)
    minus = chain.fk_batch((q[:, None, :] - dq).reshape(-1, n)).reshape(k, n, 4, 4)
    lin = (plus[..., :3, 3] - minus[..., :3, 3]) / (2 * FD_STEP)
    dR = plus[..., :3, :3] @ np.swapaxes(minus[..., :3, :3], -1, -2)
    ang = 0.5 * np.stack([dR[..., 2, 1] - dR[..., 1, 2], dR[..., 0, 2] - dR[..., 2, 0],
                          dR[..., 1, 0] - dR[..., 0, 1]], -1) / (2 * FD_STEP)
    return np.swapaxes(np.concatenate([lin, ang], -1), 1, 2)


def manipulability(chain, q, rows: str = "full") -> np.ndarray:
    """``(k,)`` Yoshikawa's measure: the product of the Jacobian's singular values
    (``sqrt(det(J J^T))`` for ``n >= 6``, ``sqrt(det(J^T J))`` below).

    Args:
        rows: ``"full"`` (6 rows; REACH's measure) or ``"position"`` (the 3 linear rows).
    """
    if rows not in ("full", "position"):
        raise ValueError(f"rows: expected 'full' or 'position', got {rows!r}")
    J = jacobian(chain, q)
    J = J[:, :3] if rows == "position" else J
    return np.prod(np.linalg.svd(J, compute_uv=False), axis=1)


@lru_cache(maxsize=32)
def _reference(chain, rows: str) -> float:
    lo, hi = chain.finite_box()
    q = np.random.default_rng(0).uniform(lo, hi, (REFERENCE_SAMPLES, chain.n))
    return float(np.max(manipulability(chain, q, rows)))


class Manipulability:
    """Raw: Yoshikawa's measure; score: it over the chain's own largest one (the maximum
    over ``REFERENCE_SAMPLES`` seeded joint samples, or ``reference``), at most 1: so a
    score means the same in every study and base placement of a chain."""

    name = "manipulability"

    def __init__(self, rows: str = "full", reference: float | None = None):
        self.rows, self.reference = rows, reference

    def raw(self, ctx: Context) -> np.ndarray:
        if self.reference is None:
            self.reference = _reference(ctx.chain, self.rows)
        return manipulability(ctx.chain, ctx.q, self.rows)

    def score(self, raw: np.ndarray) -> np.ndarray:
        return np.minimum(raw / max(self.reference, 1e-300), 1.0)


class JointMargin:
    """Raw and score: the smallest distance of a bounded joint to its nearer limit, over
    that joint's half range (1 at mid-limits, 0 at a limit; 1 when no joint is bounded)."""

    name = "joint_margin"

    def raw(self, ctx: Context) -> np.ndarray:
        lo, hi = ctx.chain.lower, ctx.chain.upper
        bounded = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
        if not np.any(bounded):
            return np.ones(len(ctx.q))
        q, lo, hi = ctx.q[:, bounded], lo[bounded], hi[bounded]
        return np.clip(np.min(np.minimum(q - lo, hi - q) / (0.5 * (hi - lo)), axis=1), 0, 1)

    def score(self, raw: np.ndarray) -> np.ndarray:
        return raw


class Clearance:
    """Raw: the exact smallest distance [m] (coal, ``CollisionChecker.verify``) of the
    checked self pairs (the collision core's pair selection) and of the moving links to
    the obstacles, at each answer (negative: penetration; inf: nothing checked). Score:
    ``(raw - margin) / span`` clipped to ``[0, 1]``: 0 in collision (below the margin),
    1 from ``span`` above it."""

    name = "clearance"

    def __init__(self, spec: ClearanceSpec):
        if not isinstance(spec, ClearanceSpec):
            raise ValueError("weights['clearance']: needs a ClearanceSpec (clearance_spec: "
                             "the URDF's collision geometry and the obstacles)")
        self.spec = spec

    def raw(self, ctx: Context) -> np.ndarray:
        checker = checker_of(self.spec, ctx.chain)
        return np.array([checker.verify(q).distance for q in ctx.q], dtype=float)

    def score(self, raw: np.ndarray) -> np.ndarray:
        return np.clip((raw - self.spec.margin) / self.spec.span, 0.0, 1.0)

    def feasible(self, raw: np.ndarray) -> np.ndarray:
        """``(k,)`` 1 where the answer is collision-free (at least the margin), else 0."""
        return (raw >= self.spec.margin).astype(float)


EVALUATORS = {"reached": Reached, "manipulability": Manipulability,
              "joint_margin": JointMargin, "clearance": Clearance}
DEFAULT_WEIGHTS = {"manipulability": 1.0, "joint_margin": 1.0}


def make_evaluators(weights: dict, clearance: ClearanceSpec | None = None) -> list:
    """``reached`` plus one evaluator per weighted name; ``clearance`` gets the spec."""
    out = [Reached()]
    for name in weights:
        if name == "reached":
            continue
        if name not in EVALUATORS:
            raise ValueError(f"weights: unknown evaluator {name!r}; known: "
                             f"{', '.join(EVALUATORS)}")
        if not (np.isfinite(weights[name]) and weights[name] >= 0):
            raise ValueError(f"weights[{name!r}]: expected a finite number >= 0, "
                             f"got {weights[name]!r}")
        out.append(Clearance(clearance) if name == "clearance" else EVALUATORS[name]())
    return out


def evaluate(ctx: Context, evaluators: list, weights: dict) -> dict:
    """``{name: raw (k,)}`` for each evaluator, ``{name}_score`` its score, and ``score``:
    the combined score (see the module docstring)."""
    out = {}
    for e in evaluators:
        out[e.name] = e.raw(ctx)
        out[f"{e.name}_score"] = e.score(out[e.name])
    others = [e.name for e in evaluators if e.name != "reached" and weights.get(e.name, 0) > 0]
    total = sum(weights[name] for name in others)
    mean = (sum(weights[name] * out[f"{name}_score"] for name in others) / total
            if others else np.ones(len(ctx.q)))
    out["score"] = out["reached"] * mean
    for e in evaluators:
        if hasattr(e, "feasible"):
            out["score"] = out["score"] * e.feasible(out[e.name])
    return out
