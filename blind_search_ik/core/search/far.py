"""Far targets: the attempts of a solve after its seed (the approach, the resume of a
stall just above the tolerances, one more descent through a limit, the restarts from random
starts), and which joints turn whole turns (and how an answer's joints are turned to the
seed: :func:`nearest_turn`).

The Python reference: ``fast_solve`` compiles the same rules, and tests compare the
outcomes. :class:`FarTargets` is a part of ``BlindSearchSolver``, whose ``_descend``,
``_meets``, ``config``, ``chain``, ``backend``, ``length``, ``_restart_box``, ``_wrap``,
``approach_step`` and ``fallback_steps`` it uses.
"""

from __future__ import annotations

import numpy as np

from ..chain import Chain
from .problem import Budget, Problem
from .waypoints import segment_count, waypoint_orientation_tolerance


def _rotary_only(chain: Chain, ok: np.ndarray, multiplier_ok) -> np.ndarray:
    """``ok (n,)`` kept only for rotary joints that drive only rotary elements, each with a
    multiplier ``m`` for which ``multiplier_ok(m)`` holds (a turn of such a joint turns
    every element it drives by whole turns)."""
    ok = ok & ~chain.is_sliding
    for e, v in enumerate(chain.src):
        if chain.prismatic[e] or not multiplier_ok(chain.mult[e]):
            ok[v] = False
    return ok


def continuous_joints(chain: Chain) -> np.ndarray:
    """``(n,)`` True for joints that a whole turn leaves the pose unchanged: rotary,
    unbounded both ways, driving only rotary elements with integer multipliers."""
    return _rotary_only(chain, np.isneginf(chain.lower) & np.isposinf(chain.upper),
                        lambda m: m == round(m))


def turn_joints(chain: Chain) -> np.ndarray:
    """``(n,)`` True for the joints an answer turns by whole turns to the seed
    (:func:`nearest_turn`): the continuous joints, and the joints whose finite range
    exceeds a whole turn (such as +-2 pi), rotary and driving only rotary elements with
    integer multipliers (a whole turn leaves the pose unchanged)."""
    span = chain.upper - chain.lower
    wide = _rotary_only(chain, np.isfinite(span) & (span > 2.0 * np.pi),
                        lambda m: m == round(m))
    return continuous_joints(chain) | wide


def nearest_turn(q: float, seed: float, lo: float, hi: float) -> float:
    """``q`` [rad] turned by whole turns to the one nearest ``seed`` [rad] within the
    limits ``[lo, hi]`` [rad]: within pi of it where the limits allow.

    The Python twin of ``fast_solve.nearest_turn`` (numba), operation for operation: tests
    compare the two bit for bit. Unbounded both ways (a continuous joint): ``seed`` plus
    the remainder of ``q - seed + pi`` modulo a turn, minus pi. Bounded: ``q + k 2 pi``
    for the integer ``k`` nearest ``(seed - q) / 2 pi``, ``k`` clamped to the turns that
    stay within the limits (the nearest allowed one), ``q`` itself if that rounds outside
    them; ``q`` outside the limits is returned as it is.
    """
    if lo == -np.inf and hi == np.inf:
        return seed + np.remainder(q - seed + np.pi, 2.0 * np.pi) - np.pi
    if not (lo <= q and q <= hi):
        return q
    turn = 2.0 * np.pi
    k = np.floor((seed - q) / turn + 0.5)
    k = min(max(k, np.ceil((lo - q) / turn)), np.floor((hi - q) / turn))
    c = q + k * turn
    if c < lo or c > hi:  # rounding at a limit: one turn less
        k -= np.sign(k)
        c = q + k * turn
    if c < lo or c > hi:
        return q
    return c

# A descent that ends within RESUME_BAND times the tolerances (a stall just
# above them, in a flat or degenerate valley) resumes from its best point with
# a fresh step and history, up to RESUMES times while it improves, before the
# search restarts from random seeds (which throw that nearly solved point away).
RESUME_BAND = 10.0
RESUMES = 4
# Restarts go straight to the target (see approach_step). After the first DIRECT_RESTARTS,
# every odd one approaches in increments of at most half the length scale and
# FALLBACK_ROTATION [rad] instead: near the joint limits straight descents from any start can
# keep stalling against a limit, where the continuation keeps the joints clear (measured: the
# two far targets of 1000 on the G1 arm that 40 straight restarts missed).
DIRECT_RESTARTS = 8
FALLBACK_ROTATION = 0.8


# An attempt that ends with a joint held at a limit, where the joint's range covers a whole
# turn up to WRAP_GAP [rad] (URDFs often give +-pi or +-3.14), descends once more with that
# joint at the same angle a turn away (or the other limit, at most WRAP_GAP off it): through
# the limit, where the descent could not go (measured on the UR arms with +-3.14 limits: 70 %
# of the first attempts that failed ended on such a limit, and 55 % of those were solved so).
WRAP_GAP = 0.1


def wrap_turns(chain: Chain) -> np.ndarray:
    """``(n,)`` a whole turn [rad] for joints whose finite range covers one up to
    ``WRAP_GAP`` (rotary, driving only rotary elements with multipliers +-1), else 0."""
    span = chain.upper - chain.lower
    ok = _rotary_only(chain, np.isfinite(span) & (span >= 2.0 * np.pi - WRAP_GAP),
                      lambda m: abs(m) == 1.0)
    return np.where(ok, 2.0 * np.pi, 0.0)


def in_increments(attempt: int) -> bool:
    """Whether attempt ``attempt`` (0: from the seed, then the restarts) approaches in the
    fallback increments (``BlindSearchSolver.fallback_steps``)."""
    return attempt > DIRECT_RESTARTS and attempt % 2 == 1


class FarTargets:
    """The far-target methods of ``BlindSearchSolver`` (a mixin: see the module docstring)."""

    def _search_with_restarts(self, prob: Problem, q0, budget: Budget, err0=None):
        cfg, rng = self.config, None
        best, best_err, used = q0, np.inf, 0
        for attempt in range(cfg.restarts + 1):
            if attempt == 0:
                q, err = self._approach(prob, q0, budget, err0)
            else:
                if rng is None:  # made on the first restart only (tracking rarely needs one)
                    rng = np.random.default_rng(cfg.random_seed)
                steps = self.fallback_steps if in_increments(attempt) else None
                q, err = self._approach(prob, rng.uniform(*self._restart_box), budget,
                                        steps=steps)
            pose = prob.pose_only() if prob.regs else prob
            q, err = self._through_limits(pose, *self._resume(pose, q, err, budget), budget)
            if err < best_err:
                best, best_err = q, err
            used = attempt
            if self._meets(prob, best, cfg.etol, cfg.orientation_tolerance) or budget.spent():
                break
        return best, used

    def _through_limits(self, prob: Problem, q, err, budget: Budget):
        """One more descent (and resume) from ``q`` with each joint that a limit holds and
        that ``wrap_turns`` allows turned a whole turn the other way (clamped), if ``q``
        does not meet the target.

        Returns:
            ``(q, err)``: the better of ``q`` and that descent's end.
        """
        cfg = self.config
        lo, hi = self.chain.lower, self.chain.upper
        at_lo = (self._wrap > 0) & (q - lo <= 1e-9)
        at_hi = (self._wrap > 0) & (hi - q <= 1e-9)
        if not (at_lo.any() or at_hi.any()) or budget.spent() or self._meets(
                prob, q, cfg.etol, cfg.orientation_tolerance):
            return q, err
        q_from = np.where(at_lo, np.minimum(q + self._wrap, hi),
                          np.where(at_hi, np.maximum(q - self._wrap, lo), q))
        q_new, err_new = self._resume(prob, *self._descend(
            prob, q_from, cfg.etol, cfg.orientation_tolerance, budget), budget)
        return (q_new, err_new) if err_new < err else (q, err)

    def _resume(self, prob: Problem, q, err, budget: Budget):
        """Resume a descent that stalled just above the tolerances (within ``RESUME_BAND``
        times them) from its best point with a fresh step, while each resume improves.

        Returns:
            ``(q, err)``: the best joints and their error (``prob``'s metric).
        """
        cfg = self.config
        etol, otol = cfg.etol, cfg.orientation_tolerance
        for _ in range(RESUMES):
            if budget.spent() or self._meets(prob, q, etol, otol) or not self._meets(
                    prob, q, etol * RESUME_BAND, otol * RESUME_BAND):
                break
            q_new, err_new = self._descend(prob, q, etol, otol, budget, err)
            if not err_new < err:
                break
            q, err = q_new, err_new
        return q, err

    def _approach(self, prob: Problem, q, budget: Budget, err=None, steps=None):
        """Step toward the target in increments of at most ``steps``: ``(position [m],
        rotation [rad])``; None: ``approach_step`` (``max_step``) and ``max_rotation_step``
        (by default one increment: the target itself).

        Returns:
            ``(q, err)`` as ``_descend`` does, for the final target.
        """
        cfg = self.config
        dist, angle = prob.measure(q)
        angle = 0.0 if cfg.position_only else angle
        linear, angular = steps or (self.approach_step, cfg.max_rotation_step)
        pieces = segment_count(dist, angle, linear, angular)
        if pieces > 1:
            T_start, T_final = self.backend.fk_batch(q[None])[0], prob.T
            wp_tol = cfg.waypoint_tolerance
            for i in range(1, pieces):
                prob.T = self.backend.interpolate_pose(T_start, T_final, i / pieces)
                q, _ = self._descend(prob, q, wp_tol,
                                     waypoint_orientation_tolerance(wp_tol, self.length), budget)
            prob.T, err = T_final, None
        if prob.regs:
            # Posture terms move the minimum off the target: settle with them
            # first, then finish on the pose error alone (a continuation).
            q, _ = self._descend(prob, q, cfg.etol, cfg.orientation_tolerance, budget, err)
            prob, err = prob.pose_only(), None
        return self._descend(prob, q, cfg.etol, cfg.orientation_tolerance, budget, err)
