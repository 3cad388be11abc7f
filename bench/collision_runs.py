"""The solves of ``bench/collisions.py``: one arm in one scene, every solver per target."""

from __future__ import annotations

import time

import numpy as np
from numba import njit

import peers as peerlib
from blind_search_ik.core.collision.compiled import clearance_batch
from blind_search_ik.core.collision.kernels import pack
from blind_search_ik.core.config import SearchConfig
from blind_search_ik.core.goals import Goal
from blind_search_ik.core.goals.clearance import ClearanceTerm
from blind_search_ik.core.goals.spec import build_term
from blind_search_ik.core.search.solver import BlindSearchSolver

RETRIES = 20  # MoveIt's fix: solves from new random seeds, at most
MODES = ("tracik", "tracik_retry", "ours_on", "ours_off")


def pose_ok(chain, q, T) -> bool:
    """The judge: within the limits and within the peers' tolerances of ``T`` (our FK)."""
    if q is None or not np.all(np.isfinite(q)):
        return False
    if np.any(q < chain.lower - 1e-9) or np.any(q > chain.upper + 1e-9):
        return False
    F = chain.fk(q)
    dR = F[:3, :3].T @ T[:3, :3]
    angle = np.arccos(np.clip(0.5 * (np.trace(dR) - 1.0), -1.0, 1.0))
    return bool(np.linalg.norm(F[:3, 3] - T[:3, 3]) <= peerlib.POS_TOL
                and angle <= peerlib.ORI_TOL)


def targets(checker, chain, count, rng) -> list:
    """Tip poses of random configurations the exact check finds clear."""
    out = []
    while len(out) < count:
        q = rng.uniform(chain.lower, chain.upper)
        if checker.verify(q).ok:
            out.append(chain.fk(q))
    return out


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def _summary(ok, hit, seconds) -> dict:
    s = np.asarray(seconds)
    solved = [h for o, h in zip(ok, hit) if o]
    return {"n": len(ok), "success": float(np.mean(ok)),
            "in_collision": float(np.mean(solved)) if solved and hit[0] is not None else 0.0,
            "median_ms": 1e3 * float(np.median(s)), "p95_ms": 1e3 * float(np.percentile(s, 95)),
            "max_ms": 1e3 * float(np.max(s)), "ms": (1e3 * s).round(4).tolist()}


def run_scene(arm, scene, margin, count, seed) -> dict:
    """Every solver on ``count`` targets of ``arm`` in ``scene``; prints and returns the rows."""
    chain = arm.case.chain
    checker = arm.checker(scene, margin)
    rng = np.random.default_rng(seed)
    goals = targets(checker, chain, count, rng)
    seeds = rng.uniform(chain.lower, chain.upper, (count, chain.n))
    retry_rng = np.random.default_rng(seed + 1)
    tracik = peerlib.TracIK(arm.case)
    solver = BlindSearchSolver(chain, SearchConfig())
    term = ClearanceTerm(checker)
    solver.solve(goals[0], seeds[0])  # compile (numba) before timing
    solver.solve(Goal([build_term("pose", target=goals[0]), term]), seeds[0])
    print(f"{arm.name} / {scene}: {chain.n} joints, {len(checker.proxy.link_pairs)} link "
          f"pairs, {len(checker.obstacles_all())} obstacles, {len(checker.proxy.s_radius)} "
          f"spheres", flush=True)
    res = {m: ([], [], []) for m in MODES}

    def add(mode, ok, hit, dt):
        res[mode][0].append(ok)
        res[mode][1].append(hit)
        res[mode][2].append(dt)

    def run_tracik(T, q0):
        (q, _), dt = _timed(lambda: tracik.solve(T, q0, "far"))
        ok = pose_ok(chain, q, T)
        add("tracik", ok, ok and not checker.verify(q).ok, dt)

    def run_retry(T, q0):
        def fix():
            q, _ = tracik.solve(T, q0, "far")
            for k in range(RETRIES):
                if k:
                    q, _ = tracik.solve(T, retry_rng.uniform(chain.lower, chain.upper), "far")
                if pose_ok(chain, q, T) and checker.verify(q).ok:
                    return True
            return False
        ok, dt = _timed(fix)
        add("tracik_retry", ok, None, dt)

    def run_ours(T, q0, goal, mode):
        r, dt = _timed(lambda: solver.solve(goal, q0))
        ok = bool(r.success) and pose_ok(chain, r.q, T)
        add(mode, ok, ok and not checker.verify(r.q).ok, dt)

    runs = {"tracik": run_tracik, "tracik_retry": run_retry,
            "ours_on": lambda T, q0: run_ours(T, q0, Goal([build_term("pose", target=T), term]),
                                              "ours_on"),
            "ours_off": lambda T, q0: run_ours(T, q0, T, "ours_off")}
    for k, (T, q0) in enumerate(zip(goals, seeds)):
        for mode in MODES[k % len(MODES):] + MODES[:k % len(MODES)]:  # rotating order
            runs[mode](T, q0)
    rows = {m: _summary(*res[m]) for m in MODES}
    for m in MODES:
        r = rows[m]
        share = "" if m == "tracik_retry" else f"{r['in_collision']:6.1%}"
        print(f"  {m:<13} success {r['success']:6.1%}  in collision {share:>6}  time/solve "
              f"median {r['median_ms']:8.2f} ms  p95 {r['p95_ms']:8.2f} ms  max "
              f"{r['max_ms']:8.2f} ms  ({r['n']} targets)", flush=True)
    print(f"  ours_on / ours_off median time: "
          f"{rows['ours_on']['median_ms'] / rows['ours_off']['median_ms']:.2f}x", flush=True)
    return rows


@njit(cache=False)
def _term_loop(kernel, T_links, params):
    out, q = np.zeros(1), np.zeros(1)
    total = 0.0
    for b in range(T_links.shape[0]):
        total += kernel(np.ascontiguousarray(T_links[b]), q, q, params, out)
    return total


def _bound_term(checker, chain):
    solver = BlindSearchSolver(chain, SearchConfig())
    goal = Goal([ClearanceTerm(checker)]).bind(chain, 1e-5, 1e-4, solver.length,
                                               solver.q_preferred, solver.joint_scale)
    return goal.hard[0]


def proxy_cost(arm, margin, seed, batch=1000) -> dict:
    """Proxy clearance per configuration (numba, after FK) against one search iteration."""
    chain = arm.case.chain
    checker = arm.checker("table", margin)
    rng = np.random.default_rng(seed + 2)
    params = pack(checker.proxy, chain)
    T_links = chain.fk_links(rng.uniform(chain.lower, chain.upper, (batch, chain.n)))
    clearance_batch(T_links[:2], params)
    per = []
    for _ in range(5):
        _, dt = _timed(lambda: clearance_batch(T_links, params))
        per.append(1e6 * dt / batch)
    kernel, term_params = _bound_term(checker, chain).compiled_form()
    T_c = np.ascontiguousarray(T_links)
    _term_loop(kernel, T_c[:2], term_params)
    term = []
    for _ in range(5):
        _, dt = _timed(lambda: _term_loop(kernel, T_c, term_params))
        term.append(1e6 * dt / batch)
    solver = BlindSearchSolver(chain, SearchConfig())
    it_us = []
    for T in targets(checker, chain, 20, rng):
        r, dt = _timed(lambda: solver.solve(T, rng.uniform(chain.lower, chain.upper)))
        if r.iterations:
            it_us.append(1e6 * dt / r.iterations)
    proxy_us, iteration_us = float(np.median(per)), float(np.median(it_us))
    term_us = float(np.median(term))
    return {"proxy_us": proxy_us, "term_us": term_us, "iteration_us": iteration_us,
            "batch": batch, "solves": len(it_us), "fraction": proxy_us / iteration_us,
            "term_fraction": term_us / iteration_us,
            "pairs": len(checker.proxy.link_pairs), "spheres": len(checker.proxy.s_radius)}
