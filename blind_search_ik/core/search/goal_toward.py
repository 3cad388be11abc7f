"""The pose kernels toward a pose that meets a goal's one hard term.

A ``free_axis`` or ``axis_bounds`` term is met by a family of poses. Its given target
is one of them, and the first the pose kernels go to: one attempt from the seed (the
pose goal's first attempt; measured on eight arms, 6 and 7 joints, tracking, far and
edge targets, it needs fewer iterations on average than the member nearest the seed,
which can need a joint past a limit close by). When it is missed: one attempt toward
the member nearest the seed (``Term.nearest_pose``); then the kernels' restarts toward
the given target (the pose goal's random starts, its seed attempt not repeated); then
restarts from random seeds within the limits (the solver's generator and box), each
toward the nearest pose at its own seed; all within half the budget. The goal's own
test decides each time.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..result import CONVERGED, SearchResult
from .problem import Budget


def toward(solver, bound, near, q_start, budget: Budget, q0, t0, clamped) -> SearchResult:
    """Solve toward the given target, then ``near = bound.nearest(...)``, from
    ``q_start``, then from restarts, within half the budget; success by the goal's own
    test. ``q0``: the clamped seed."""
    cfg = solver.config
    T_near, changes, q_pref = near
    half = max(1, cfg.max_iterations // 2)
    state = _Attempts(solver, bound, budget, q0)
    term = bound.pose_term()
    given = None if term is None else term.fields.get("target")
    if given is None or given is T_near:  # no given pose, or it is the nearest one (the
        # pose term beside a check-only term: its target itself, Goal.nearest)
        state.run(toward_solver(solver, changes, q_pref), T_near, q_start)
        if not state.ok and given is not None:
            state.given_restarts(toward_solver(solver, changes, q_pref, cfg.restarts), given,
                                 q_start, t0)
    elif turns_last_joint(solver, term):  # the nearest pose: the seed's last joint kept
        state.run(toward_solver(solver, changes, q_pref), T_near, q_start)
        if not state.ok:
            state.attempt = 1
            state.run(toward_solver(solver, given_changes(term, changes), q_pref, cfg.restarts),
                      given, q_start)
    else:  # the given pose first, with the term's own tolerances; then the nearest one
        exact = given_changes(term, changes)
        state.run(toward_solver(solver, exact, q_pref), given, q_start)
        if not state.ok:
            state.attempt = 1
            state.run(toward_solver(solver, changes, q_pref), T_near, q_start)
        if not state.ok:
            state.given_restarts(toward_solver(solver, exact, q_pref, cfg.restarts), given,
                                 q_start, t0)
    rng = None
    while not state.ok and state.attempt < cfg.restarts and budget.used < half and \
            time.perf_counter() - t0 < 0.5 * cfg.timeout:
        rng = rng or np.random.default_rng(cfg.random_seed)
        state.attempt += 1
        found = nearest_at(solver, bound, rng.uniform(*solver._restart_box))
        if found is None:
            continue
        (T, changes, q_pref), q_r = found
        state.run(toward_solver(solver, changes, q_pref), T, q_r)
    p_err, o_err = largest(bound, state.errors)
    out = SearchResult.of(state.q, state.ok, p_err, o_err, budget.used,
                          CONVERGED if state.ok else state.reason, time.perf_counter() - t0,
                          state.attempt, clamped)
    out.__dict__["term_errors"] = state.errors
    return out


def turns_last_joint(solver, term) -> bool:
    """Whether the poses that meet ``term`` (bound) are its given one turned about an
    axis (``Term.free_rotation``) that is the chain's last joint's, through the tip
    origin: then each is reached by the given pose's joints with the last one turned, and
    the one nearest the seed keeps the seed's last joint (the first target of
    :func:`toward`)."""
    roll = solver.__dict__.get("_roll_axis", False)
    if roll is False:
        roll = solver._roll_axis = roll_axis(solver.chain)
        roll = solver._roll_axis = None if roll is None else tuple(roll.tolist())
    if roll is None or term.index != len(solver.chain.link_names) - 1:
        return False
    axis = term.free_rotation()
    if axis is None:
        return False
    x, y, z = axis.tolist()
    return abs(abs(x * roll[0] + y * roll[1] + z * roll[2]) - 1.0) < 1e-9


def roll_axis(chain):
    """``(3,)`` the unit axis, in the tip frame, of the chain's last joint when it turns
    the tip about a line through the tip origin (the same at two configurations), else
    None (a sliding last joint, or a tip off the joint's axis)."""
    if chain.is_sliding[-1]:
        return None
    from ..kinematics import matrix_to_rotvec
    step, axes = 1e-3, []
    for q in (chain.mid, chain.mid + 0.25):
        q_turned = np.array(q, dtype=float)
        q_turned[-1] += step
        D = np.linalg.inv(chain.fk(q)) @ chain.fk(q_turned)
        w = matrix_to_rotvec(D[:3, :3]) / step
        if np.linalg.norm(D[:3, 3]) > 1e-9 * max(1.0, chain.length_scale()) or \
                np.linalg.norm(w) < 0.5:
            return None
        axes.append(w / np.linalg.norm(w))
    return axes[0] if abs(float(axes[0] @ axes[1]) - 1.0) < 1e-9 else None


def given_changes(term, changes: dict) -> dict:
    """The kernels' settings toward ``term``'s given target: ``changes`` with the term's
    own orientation tolerance. A pose within it of the given target meets the term (its
    offset and rotation vector there are at most the distance and the angle), where the
    nearest pose of a box of bounds needs a share of it (``Term.nearest_share``)."""
    if term.nearest_share == 1.0 or "orientation_tolerance" not in changes:
        return changes
    return dict(changes, orientation_tolerance=float(term.tolerances[1]))


class _Attempts:
    """The attempts of :func:`toward`: the last answer, whether it meets the goal, its
    errors, the failure reason and the number of attempts after the first."""

    def __init__(self, solver, bound, budget: Budget, q0):
        self.solver, self.bound, self.budget, self.q0 = solver, bound, budget, q0
        self.q, self.ok, self.errors, self.reason, self.attempt = None, False, {}, "", 0

    def run(self, kernels, T, q_start):
        """One solve of ``kernels`` toward ``T`` from ``q_start``."""
        result = kernels.solve(T, q_start)
        self._take(result.q, result.iterations, result.reason)

    def given_restarts(self, kernels, T, q_start, t0):
        """The kernels' restarts toward ``T`` after their first attempt (the first
        :meth:`run`), compiled when the kernels are; else their whole solve again."""
        if kernels.compiled_solve is None or kernels.compiled_descent is None:
            self.run(kernels, T, q_start)
            self.attempt += 1
            return
        from .compiled import restarts_toward
        cfg = kernels.config
        sub = Budget(max(0, cfg.max_iterations - self.budget.used),
                     cfg.timeout - (time.perf_counter() - t0))
        q, _, _, met, restarts = restarts_toward(kernels, T, self.first, self.q0, sub)
        self.attempt += restarts
        self._take(q, sub.used, "" if met else
                   kernels._failure_reason(q, sub))

    def _take(self, q, iterations, reason):
        self.budget.left -= iterations
        self.budget.used += iterations
        if self.q is None:
            self.first = q
        self.q, self.reason = q, reason
        self.ok, self.errors, _ = report(self.solver, self.bound, q, self.q0)


def nearest_at(solver, bound, q):
    """``(bound.nearest at q, q clamped)``, compiled when it can; None when there is no
    nearest pose there."""
    found = fast_nearest(solver, bound, q)
    if found is not None:
        return None if found[0] is None else (found[0], found[1])
    q = solver.chain.clamp(q)
    near = bound.nearest(solver.chain.fk_links(q[None])[0])
    return None if near is None else (near, q)


def toward_solver(solver, changes: dict, q_pref, restarts: int = 0):
    """The pose kernels' solver for :func:`toward`: ``changes`` with tolerances the
    kernels take, half the budget and ``restarts`` of its own (kept on ``solver`` per
    setting)."""
    cache = solver.__dict__.setdefault("_toward_solvers", {})
    key = (tuple(changes.items()), None if q_pref is None else q_pref.tobytes(), restarts)
    found = cache.get(key)
    if found is None:
        cfg = solver.config
        if solver.backend.kernels is not None:
            from .goal_polish_compiled import preload
            preload(solver)  # a fallback search's kernels: loaded once, outside the budget
        full = dict(changes, etol=min(max(changes["etol"], 1e-9), 1.0),
                    orientation_tolerance=min(max(changes["orientation_tolerance"], 1e-9), 3.2),
                    max_iterations=max(1, cfg.max_iterations // 2),
                    timeout=max(1e-4, 0.5 * cfg.timeout), restarts=restarts)
        found = cache[key] = kernel_solver(solver, full, q_pref)
    return found


def report(solver, bound, q, seed):
    """``bound.report(q, seed)``, from the terms' compiled forms when it can (a check-only
    term its compiled form finds unmet: its own test of one configuration decides, coal
    for the clearance)."""
    if solver.backend.kernels is None:
        return bound.report(q, seed)
    from .goal_fast import report as compiled_report
    return compiled_report(solver, bound, q, seed)


def fast_nearest(solver, bound, q_seed):
    """``goal_fast.nearest`` when numba is on and the goal's one hard term has a compiled
    nearest pose, else None."""
    if solver.backend.kernels is None or len(bound.hard) != 1:
        return None
    from .goal_fast import nearest
    return nearest(solver, bound, q_seed)


def kernel_solver(solver, changes: dict, q_pref):
    """``solver`` itself when ``changes`` and ``q_pref`` are its settings, else a solver
    with them (built once per setting and kept on ``solver``)."""
    cfg = solver.config
    same = all(getattr(cfg, k) == v for k, v in changes.items())
    if same and (q_pref is None or np.array_equal(q_pref, solver.q_preferred)):
        return solver
    cache = solver.__dict__.setdefault("_goal_solvers", {})
    key = (tuple(sorted(changes.items())), None if q_pref is None else q_pref.tobytes())
    if key not in cache:
        cache[key] = type(solver)(solver.chain, cfg.replace(**changes),
                                  solver.q_preferred if q_pref is None else q_pref)
    return cache[key]


def largest(bound, errors: dict):
    """``(position error [m], orientation error [rad])``: the largest hard part of each
    unit (0 when the goal has none)."""
    p = o = 0.0
    for t in bound.hard:
        for suffix, unit in t.parts:
            value = errors[t.name if len(t.parts) == 1 else f"{t.name}.{suffix}"]
            if unit == "m":
                p = max(p, value) if math.isfinite(value) else math.inf
            else:
                o = max(o, value) if math.isfinite(value) else math.inf
    return p, o
