"""Targets, the shared judge, and the timed loops of the benchmark.

Every answer of every peer is judged by :func:`judge` with OUR chain's FK:
position within 2e-5 m, orientation within 1e-4 rad, inside the joint limits.
"""

from __future__ import annotations

import math
import time

import numpy as np

POS_TOL, ORI_TOL = 2e-5, 1e-4     # [m], [rad]
LIMIT_SLACK = 1e-9                # [rad] or [m] beyond a limit still counted inside
MAX_STEP, MAX_TURN = 1e-3, math.radians(0.5)   # tracking: largest Cartesian step


def finite_limits(chain):
    """``(lo, hi)`` with unbounded joints replaced by [-pi, pi]."""
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    return lo, hi


def rotation_angle(Ra, Rb) -> float:
    """Angle [rad] of ``Ra^T Rb``, accurate near 0 (atan2 form)."""
    R = Ra.T @ Rb
    s = 0.5 * math.sqrt((R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2
                        + (R[1, 0] - R[0, 1]) ** 2)
    return math.atan2(s, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0))


def continuous_mask(chain) -> np.ndarray:
    """``(n,)`` True for the joints with no limits (URDF ``continuous``)."""
    return ~np.isfinite(chain.lower) & ~np.isfinite(chain.upper)


def judge(chain, T, q, seed=None):
    """The one FK check for every peer.

    Args:
        chain: our chain, whose FK judges.
        T: ``(4, 4)`` target pose in the base frame.
        q: ``(n,)`` the answer, or None.
        seed: ``(n,)`` the seed the answer was solved from; when given, a
            continuous joint counts only within pi of it (an answer
            whole turns away from its seed would spin a real robot).

    Returns:
        ``(ok, position error [m], orientation error [rad])``; ``ok`` is False
        for ``q is None``, a non-finite ``q``, one outside the limits, or a
        continuous joint more than pi from ``seed``.
    """
    if q is None or not np.all(np.isfinite(q)):
        return False, math.inf, math.inf
    q = np.asarray(q, float)
    Tq = chain.fk(q)
    p_err = float(np.linalg.norm(Tq[:3, 3] - T[:3, 3]))
    o_err = rotation_angle(Tq[:3, :3], T[:3, :3])
    inside = bool(np.all(q >= chain.lower - LIMIT_SLACK) and np.all(q <= chain.upper + LIMIT_SLACK))
    if seed is not None:
        cont = continuous_mask(chain)
        inside = inside and bool(np.all(np.abs(q[cont] - np.asarray(seed, float)[cont])
                                        <= math.pi + LIMIT_SLACK))
    return (p_err <= POS_TOL and o_err <= ORI_TOL and inside), p_err, o_err


def far_targets(chain, rng, count):
    """``count`` reachable poses: FK of uniform random joint values within the limits."""
    lo, hi = finite_limits(chain)
    return [chain.fk(q) for q in rng.uniform(lo, hi, (count, chain.n))]


def tracking_path(chain, rng, length):
    """A smooth path of poses: a joint-space random walk within the limits.

    Each step moves the tip by at most 1 mm and 0.5 deg (checked); the step
    size adapts to stay between half and all of that bound.

    Returns:
        ``(q0, targets)``: the start configuration (the first seed) and
        ``length`` target poses after it.
    """
    lo, hi = finite_limits(chain)
    margin = 0.05 * (hi - lo)
    q = rng.uniform(lo + 2 * margin, hi - 2 * margin)
    q0, T = q.copy(), chain.fk(q)
    d = rng.normal(size=chain.n)
    size, out = 1e-3, []
    while len(out) < length:
        d = 0.8 * d / np.linalg.norm(d) + 0.2 * rng.normal(size=chain.n) / math.sqrt(chain.n)
        d /= np.linalg.norm(d)
        while True:
            q_new = q + size * d
            out_lo, out_hi = q_new < lo + margin, q_new > hi - margin
            d = np.where(out_lo | out_hi, -d, d)          # bounce off the limits
            q_new = np.clip(q + size * d, lo + margin, hi - margin)
            T_new = chain.fk(q_new)
            dp = np.linalg.norm(T_new[:3, 3] - T[:3, 3])
            da = rotation_angle(T[:3, :3], T_new[:3, :3])
            if dp <= MAX_STEP and da <= MAX_TURN:
                break
            size *= 0.5
        if dp < 0.5 * MAX_STEP and da < 0.5 * MAX_TURN:
            size *= 1.5
        q, T = q_new, T_new
        out.append(T)
    return q0, out


def check_steps(targets, T_start):
    """Largest Cartesian step (m, rad) along a path; raises if above the bound."""
    worst_p = worst_a = 0.0
    prev = T_start
    for T in targets:
        worst_p = max(worst_p, float(np.linalg.norm(T[:3, 3] - prev[:3, 3])))
        worst_a = max(worst_a, rotation_angle(prev[:3, :3], T[:3, :3]))
        prev = T
    if worst_p > MAX_STEP + 1e-12 or worst_a > MAX_TURN + 1e-12:
        raise AssertionError(f"tracking path step {worst_p:.3g} m / {worst_a:.3g} rad "
                             "exceeds 1 mm / 0.5 deg")
    return worst_p, worst_a


def met_targets(chain, rng, count):
    """``count`` pairs ``(T, q)``: ``T`` is the FK of ``q``, so the seed ``q`` already meets it."""
    lo, hi = finite_limits(chain)
    return [(chain.fk(q), q) for q in rng.uniform(lo, hi, (count, chain.n))]


def solve_far(peer, T, seed, mode="far"):
    """One timed solve from ``seed`` (``mode`` as the peer takes it: ``"far"``, ``"overhead"``).

    Returns:
        the record ``(wall time [s], ok, p_err, o_err, iterations, CPU time [s])``;
        the CPU time is the process's (all its threads), which other processes
        on the machine disturb far less than the wall time.
    """
    c0, t0 = time.process_time(), time.perf_counter()
    q, iters = peer.solve(T, seed, mode)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    return (dt, *judge(peer.chain, T, q, seed), iters, cpu)


def follow_path(peer, q0, targets, mode="tracking", deadline=math.inf):
    """Follow one path from ``q0``, seeding each solve from the peer's own previous answer.

    ``mode`` is passed to the peer: ``"tracking"`` (ours: ``Tracker``) or
    ``"stateless"`` (ours: ``solve(T, q_previous)``); the other peers have one way.
    The path stops early once ``time.perf_counter()`` passes ``deadline``.

    A peer that returns no answer (TRAC-IK on failure) keeps its last seed.

    Returns:
        ``(records, jump)``: one record per pose as in :func:`solve_far`, and
        the largest joint jump [rad or m] between consecutive successful answers.
    """
    peer.reset()
    records, jump, seed, prev_ok = [], 0.0, q0, True
    for T in targets:
        c0, t0 = time.process_time(), time.perf_counter()
        if t0 > deadline:
            break
        q, iters = peer.solve(T, seed, mode)
        dt, cpu = time.perf_counter() - t0, time.process_time() - c0
        ok, p_err, o_err = judge(peer.chain, T, q, seed)
        records.append((dt, ok, p_err, o_err, iters, cpu))
        if ok and prev_ok:
            jump = max(jump, float(np.max(np.abs(np.asarray(q) - seed))))
        prev_ok = ok
        if q is not None and np.all(np.isfinite(q)):
            seed = np.asarray(q, float)
    return records, jump


def summarize(records, jump=None):
    """Success %, median / p95 wall time and median CPU time [us], iterations of one cell."""
    if not records:
        return {"n": 0}
    t = np.array([r[0] for r in records]) * 1e6
    ok = np.array([r[1] for r in records])
    its = [r[4] for r in records if r[4] is not None]
    out = {"n": len(records), "success_pct": 100.0 * ok.mean(),
           "median_us": float(np.median(t)), "p95_us": float(np.percentile(t, 95)),
           "median_cpu_us": float(np.median([r[5] for r in records])) * 1e6,
           "median_us_success": float(np.median(t[ok])) if ok.any() else None,
           "max_pos_err_success": float(max(r[2] for r in records if r[1])) if ok.any() else None}
    if its:
        out["median_iterations"] = float(np.median(its))
        out["mean_iterations"] = float(np.mean(its))
        out["p95_iterations"] = float(np.percentile(its, 95))
        per_it = t[[r[4] is not None and r[4] > 0 for r in records]]
        cnt = np.array([r[4] for r in records if r[4] is not None and r[4] > 0], float)
        if cnt.size:
            out["median_us_per_iteration"] = float(np.median(per_it / cnt))
    if jump is not None:
        out["max_joint_jump"] = jump
    return out
