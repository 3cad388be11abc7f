"""The blind search (Algorithm 1), extended to far targets and long chains."""

from __future__ import annotations

import math
import time

import numpy as np

from .. import pose_error as pe
from ..chain import Chain
from ..checks import reach_problem, target_problem
from ..config import SearchConfig
from ..result import AT_LIMITS, CONVERGED, INVALID_TARGET, NOT_CONVERGED, SearchResult
from . import compiled
from .backend import c64, make_backend
from .batch import BatchResult, solve_batch
from .goal_solve import is_goal, solve_goal, solve_goal_batch
from .grid import BlockGrid
from .model_step import MAX_MODEL_STEPS, MODEL_DAMPING
from .far import (DIRECT_RESTARTS, FALLBACK_ROTATION, RESUME_BAND, RESUMES, FarTargets,
                  nearest_turn, turn_joints, wrap_turns)
from .problem import Budget, Problem

# Pattern moves: extrapolate along the move since the 1st, 2nd, 4th and 8th
# last accepted point, by 1, 2, 4 and 8 times (measured on ur5 and panda:
# median iterations 42 -> 12 for 3 mm moves).
_PATTERN_LAGS = (1, 2, 4, 8)
_PATTERN_GAINS = np.array([1.0, 2.0, 4.0, 8.0])
# Largest extrapolation per joint, in current steps (8 lags x gain 8: what one
# window of grid steps can reach without compounding on earlier extrapolations).
PATTERN_CAP = 64.0

# A descent outside the resume band (far.RESUME_BAND) whose total error fell by less than
# _STALL_PROGRESS (a fraction) over its last _STALL_WINDOW iterations sits in a local
# minimum: it stops, and the search restarts. (Measured on far targets: such descents found
# their minimum in ~10 iterations, then crept by rounding-sized steps for ~50 more until the
# step fell below 1e-14. A descent can also pause on a plateau and then converge: 13 flat
# iterations in test_descent_regrows_its_step_after_a_stall, hence a window of 20.)
_STALL_WINDOW = 20
_STALL_PROGRESS = 1e-3


class BlindSearchSolver(FarTargets):
    """Cubero's blind search IK over a chain: FK only, every combination per step."""

    def __init__(self, chain: Chain, config: SearchConfig | None = None, q_preferred=None):
        """Precompute the per-block combination grids.

        Args:
            chain: the serial chain.
            config: tuning values; ``SearchConfig()`` if None.
            q_preferred: ``(n,)`` preferred posture for ``posture_weight``;
                the mid-limit configuration if None.
        """
        self.chain = chain
        self.config = config or SearchConfig()
        self.reach = chain.reach()
        self.length = chain.length_scale()  # of the error metric and the step rule
        # Increments toward a far target: ``max_step``, by default none (one descent goes
        # straight to the target). Measured on 20 robots of 3-20 joints, 100 far targets
        # each: the same share needs restarts as with increments of half the length scale,
        # with 6-94 % fewer iterations per target (mean; paper_leg: median 50 -> 4).
        self.approach_step = self.config.max_step
        self.fallback_steps = (min(self.config.max_step, 0.5 * self.length),
                               min(self.config.max_rotation_step, FALLBACK_ROTATION))
        self.backend = make_backend(chain, self.config.kernel)  # numpy or numba, once
        self.q_preferred = (chain.mid if q_preferred is None
                            else self._check_q(q_preferred, "q_preferred"))
        self._sliding = chain.is_sliding  # a property that builds the array: once here
        self.joint_scale = np.where(self._sliding, self.length, 1.0)
        self._sweeps = self._make_sweeps(self.config.block_size)
        self._restart_box = chain.finite_box()
        self._turns = turn_joints(chain)  # answers turned to the seed; extra seeds near it
        self._wrap = wrap_turns(chain)
        self._mid = chain.mid
        cfg = self.config
        self._tols = (cfg.etol, math.inf if cfg.position_only else cfg.orientation_tolerance)
        # The whole descent in one compiled call: numba kernels (every block sweep of a
        # long chain in it too), no posture terms (the Python loop in _descend is the
        # reference; tests compare them).
        self.compiled_descent = self._compiled_descent_args()
        # ... and the whole solve on its common path (seed checks, attempts, restarts)
        self.compiled_solve = self._compiled_solve_args()
        self._n = chain.n
        self._no_extra = np.empty((0, chain.n))

    def _make_sweeps(self, size: int):
        """Block partitions; long chains alternate two offset partitions."""
        n = self.chain.n
        if n <= size:
            return [[BlockGrid(self.chain, range(n))]]
        cuts_a = list(range(0, n, size)) + [n]
        cuts_b = [0] + list(range(size // 2 or 1, n, size)) + [n]
        return [[BlockGrid(self.chain, range(a, b)) for a, b in zip(c[:-1], c[1:])
                 if b > a]
                for c in (cuts_a, cuts_b)]

    def _check_q(self, q, name: str) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.chain.n,):
            raise ValueError(f"{name}: expected shape ({self.chain.n},) for joints "
                             f"{list(self.chain.joint_names)}, got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"{name} contains NaN or inf: {q.tolist()}")
        return q

    # ------------------------------------------------------------------ public
    def solve(self, T_base_target, q_seed=None, extra_seeds=None) -> SearchResult:
        """Solve IK for one target pose, or for a goal.

        Args:
            T_base_target: ``(4, 4)`` target pose of the tip in the base frame, or a
                :class:`~blind_search_ik.core.goals.Goal` (a term, or a list of
                terms): then ``result.term_errors`` holds each term's error and a
                failure's ``reason`` names the unmet terms.
            q_seed: ``(n,)`` start configuration; mid-limits if None. A seed
                outside the limits is clamped (``result.seed_clamped``).
            extra_seeds: optional ``(k, n)`` further starts (for example a
                tracking extrapolation); the one with the lowest error is used.
                A start that already meets the target is the answer as it is:
                ``q_seed`` first, then the extra seeds in order.

        Returns:
            A SearchResult; on failure ``success`` is False and ``reason`` says why.

        Raises:
            ValueError: for wrong shapes, or a NaN or inf seed.
        """
        if type(T_base_target) is not np.ndarray and is_goal(T_base_target):
            return solve_goal(self, T_base_target, q_seed, extra_seeds)
        t0 = time.perf_counter()
        T = c64(T_base_target)  # the kernels' one array type, a copy only when needed
        if T.shape != (4, 4):
            raise ValueError(f"T_base_target: expected (4, 4), got {T.shape}")
        q_in = self._mid if q_seed is None else c64(q_seed)
        if q_in.shape != (self._n,):
            self._check_q(q_in, "q_seed")  # raises, saying what was expected
        extra = None
        if extra_seeds is not None:
            extra = np.asarray(extra_seeds, dtype=float)
            if extra.ndim != 2 or extra.shape[1] != self._n:
                raise ValueError(f"extra_seeds: expected shape (k, {self._n}), "
                                 f"got {extra.shape}")
        if self.compiled_solve is not None and self.compiled_descent is not None:
            return compiled.solve(self, *self.compiled_solve, T, q_in, extra, t0)
        q0, finite, clamped, rigid, p_err, o_err = self.backend.seed_check(q_in, T)
        if not finite:
            self._check_q(q_in, "q_seed")  # raises on the NaN or inf
        if rigid:
            hit = self._seed_that_meets(q0, p_err, o_err, extra, T)
            if hit is not None:  # no set-up, no search: the search would return it as it is
                q_hit, p_hit, o_hit = hit
                q_hit.setflags(write=False)
                return SearchResult(q_hit, True, p_hit, o_hit, 0, CONVERGED,
                                    time.perf_counter() - t0, 0, clamped)
        invalid = "" if rigid else target_problem(T)
        if invalid:
            return self._result(q0, T, False, f"{INVALID_TARGET}: {invalid}", 0, t0, 0, clamped)
        prob, err0, seed = self._problem(T, q0), None, q0
        if extra is not None:
            starts = self.chain.clamp(np.vstack([q0[None], extra]))
            starts = starts[np.all(np.isfinite(starts), axis=1)]
            errs, T_tips = prob.evaluate(starts)
            k = int(np.argmin(errs))
            q0, err0 = starts[k], errs[k]
            prob.measure(q0, T_tips[k])
        budget = Budget(self.config.max_iterations, self.config.timeout)
        far = reach_problem(self.chain, T, self.config.etol, self.reach)
        if far:
            q, _ = self._descend(prob, q0, self.config.etol, self.config.orientation_tolerance,
                                 budget, err0)
            return self._result(self._nearest_turn(q, seed), T, False, far, budget.used, t0, 0,
                                clamped, prob)
        q, restarts = self._search_with_restarts(prob, q0, budget, err0)
        q = self._nearest_turn(q, seed)
        ok = self._meets(prob, q, self.config.etol, self.config.orientation_tolerance)
        reason = CONVERGED if ok else self._failure_reason(q, budget)
        return self._result(q, T, ok, reason, budget.used, t0, restarts, clamped, prob)

    def solve_batch(self, targets, seeds=None, threads=None) -> BatchResult:
        """Solve many targets, in parallel over ``threads`` threads (default: every core).

        Args:
            targets: ``(k, 4, 4)`` target poses in the base frame, or a list of ``k``
                goals (solved one after the other, in this thread).
            seeds: ``(k, n)`` one seed per target, ``(n,)`` one for all, or None
                (mid-limits).
            threads: worker threads; None: every core this process may use.

        Returns:
            A :class:`~.batch.BatchResult` of arrays; row ``i`` equals
            ``solve(targets[i], seeds[i])`` (with the iteration budget; a time
            budget that runs out depends on the load).

        Raises:
            ValueError: for wrong shapes, a NaN or inf seed, or ``threads < 1``.
        """
        if isinstance(targets, (list, tuple)) and targets and \
                type(targets[0]) is not np.ndarray and is_goal(targets[0]):
            return solve_goal_batch(self, targets, seeds)
        return solve_batch(self, targets, seeds, threads)

    def _problem(self, T, q_seed) -> Problem:
        """The error function of one solve, from this solver's settings."""
        cfg, paper = self.config, self.config.metric == "paper"
        regs = [(w, ref) for w, ref in ((cfg.posture_weight, self.q_preferred),
                                        (cfg.displacement_weight, q_seed)) if w > 0]
        return Problem(self.backend, T, cfg.Kp if paper else cfg.Kp / self.length ** 2,
                       0.0 if cfg.position_only else cfg.Ka, paper, regs, self.joint_scale)

    # ------------------------------------------------------------------ Algorithm 1
    def _descend(self, prob: Problem, q, pos_tol: float, ori_tol: float, budget: Budget,
                 err=None):
        """Steps 4-7 of Algorithm 1 from ``q`` until the tolerances, cmax or the budget.

        Returns:
            ``(q, err)``: the best joints and their total error.
        """
        if self.compiled_descent is not None and prob.reg is None:
            return self._descend_compiled(prob, q, pos_tol, ori_tol, budget, err)
        cfg = self.config
        if err is None:
            err = prob.evaluate(q[None])[0][0]
        p_err, o_err = prob.measure(q)
        scale, history, err_at = 1.0, [q], [err]  # err_at[c]: the error before iteration c
        for c in range(cfg.cmax):
            if p_err <= pos_tol and (cfg.position_only or o_err <= ori_tol):
                break
            if c >= _STALL_WINDOW and err > (1.0 - _STALL_PROGRESS) * err_at[c - _STALL_WINDOW] \
                    and not self._meets_band(p_err, o_err, pos_tol, ori_tol):
                break  # stalled far from the tolerances: a local minimum
            step = self._step(p_err, o_err) * scale
            if step.max() < 1e-14 or not budget.spend():
                break
            q_try, q_model = self._sweep(prob, q, step, self._sweeps[c % len(self._sweeps)])
            cand = self._pattern_moves(q_try, history, step) if cfg.pattern_moves \
                else q_try[None]
            if q_model is not None:
                cand = np.vstack([cand, q_model[None]])
            errs, T_tips = prob.evaluate(cand)
            k = int(np.argmin(errs))
            if errs[k] < err:
                q, err = cand[k], errs[k]
                p_err, o_err = prob.measure(q, T_tips[k])
                history.append(q)
                scale = min(1.0, scale / cfg.step_reduction)  # regrow after a success
            else:
                scale *= cfg.step_reduction
            err_at.append(err)
        return q, err

    def _meets_band(self, p_err, o_err, pos_tol, ori_tol) -> bool:
        """Whether the errors are within ``RESUME_BAND`` times the tolerances."""
        return p_err <= RESUME_BAND * pos_tol and (self.config.position_only or
                                                    o_err <= RESUME_BAND * ori_tol)

    def _compiled_descent_args(self):
        """The fixed arguments of ``fast_kernels.descend``, or None where it does not apply."""
        fast = self.backend.kernels
        if fast is None:
            return None
        cfg, ch = self.config, self.chain
        rule = np.array([1.0 if cfg.step_mode == "auto" else 0.0, cfg.step_gain, cfg.k,
                         cfg.rotary_step, cfg.sliding_step, self.length, _STALL_WINDOW,
                         _STALL_PROGRESS, RESUME_BAND])
        one = len(self._sweeps) == 1 and len(self._sweeps[0]) == 1
        sweeps = fast.no_sweeps() if one else compiled.pack_sweeps(self.backend, self._sweeps)
        return (fast, self.backend.block_structure(self._sweeps[0][0]),
                np.array(ch.lower, dtype=float), np.array(ch.upper, dtype=float),
                np.array(self._sliding, dtype=np.bool_), rule,
                np.array(_PATTERN_LAGS, dtype=np.int64), _PATTERN_GAINS.copy(), sweeps)

    def _compiled_solve_args(self):
        """``(fast_solve module, SolveStructure)`` for ``compiled.solve``, or None where
        it does not apply (no compiled descent, or posture terms)."""
        cfg = self.config
        if self.compiled_descent is None or cfg.posture_weight > 0 or \
                cfg.displacement_weight > 0:
            return None
        from . import fast_solve
        return (fast_solve, *compiled.solve_structure(self, fast_solve, self.compiled_descent,
                                                     RESUME_BAND, RESUMES, PATTERN_CAP,
                                                     DIRECT_RESTARTS))

    def _descend_compiled(self, prob: Problem, q, pos_tol, ori_tol, budget: Budget, err):
        """``_descend`` in one call of ``fast_kernels.descend``; the time budget is checked
        before it (so it can overrun by one descent, at most ``cmax`` iterations)."""
        cfg = self.config
        fast, st, lo, hi, sliding, rule, lags, gains, sweeps = self.compiled_descent
        if err is None:
            err = prob.evaluate(q[None])[0][0]
        p_err, o_err = prob.measure(q)
        max_it = 0 if budget.spent() else min(cfg.cmax, budget.left)
        q, err, _, _, used = fast.descend(
            st, lo, hi, sliding, c64(q), float(err), float(p_err), float(o_err),
            c64(prob.T), prob.w_pos, prob.w_ang, prob.paper, float(pos_tol),
            float(ori_tol), cfg.position_only, rule, int(max_it), cfg.model_steps,
            cfg.pattern_moves, MAX_MODEL_STEPS, MODEL_DAMPING, PATTERN_CAP, gains, lags,
            cfg.step_reduction, sweeps)
        budget.left -= used
        budget.used += used
        return q, err

    def _sweep(self, prob: Problem, q, step, grids):
        """One iteration's search over every block: the paper's best combination,
        and (with ``model_steps``) the model step of a single block.

        Returns:
            ``(q_best, q_model)``; ``q_model`` is None when not used. With
            several blocks each block's model step competes with its best
            combination at once (FK), and the winner is the next block's start.
        """
        use_model, search = self.config.model_steps, self.backend.block_search
        if len(grids) == 1:
            q_best, _, q_model = search(grids[0], q, step, prob.T, prob.w_pos, prob.w_ang,
                                        prob.paper, prob.reg, use_model)
            return q_best, q_model
        for grid in grids:
            q, _, q_model = search(grid, q, step, prob.T, prob.w_pos, prob.w_ang, prob.paper,
                                   prob.reg, use_model)
            if q_model is not None:
                pair = np.vstack([q, q_model])
                q = pair[int(np.argmin(prob.evaluate(pair)[0]))]
        return q, None

    def _pattern_moves(self, q_try, history, step) -> np.ndarray:
        """``q_try`` and its extrapolations along the last accepted moves (Hooke-Jeeves).

        Each joint's extrapolation is capped at ``PATTERN_CAP`` current steps:
        uncapped, an accepted extrapolation enters the history and the next one
        is up to 8 times longer, so along a flat direction (a continuous joint,
        a self-motion) the moves grow geometrically.

        Returns:
            ``(k, n)`` candidates, clamped; row 0 is ``q_try`` itself.
        """
        anchors = [history[-h] for h in _PATTERN_LAGS if len(history) >= h]
        moves = q_try[None] - np.array(anchors)
        cap = PATTERN_CAP * step
        ext = np.minimum(np.maximum(_PATTERN_GAINS[None, :, None] * moves[:, None, :], -cap), cap)
        cand = q_try[None, None] + ext
        return self.chain.clamp(np.vstack([q_try[None], cand.reshape(-1, len(q_try))]))

    def _step(self, p_err: float, o_err: float) -> np.ndarray:
        """Per-joint step: rotary [rad] and sliding [m], from the current error."""
        cfg, L = self.config, self.length
        o_err = 0.0 if cfg.position_only else o_err
        if cfg.step_mode == "auto":
            e = p_err / L  # not math.hypot: its last bit differs from the compiled one
            delta = cfg.step_gain * math.sqrt(e * e + o_err * o_err)
            rot, slide = min(delta, cfg.rotary_step), min(delta * L, cfg.sliding_step)
        else:
            e = p_err + L * o_err
            rot, slide = min(cfg.k * e, cfg.rotary_step), min(e, cfg.sliding_step)
        return np.where(self._sliding, slide, rot)

    # ------------------------------------------------------------------ helpers
    def _seed_that_meets(self, q0, p_err, o_err, extra, T):
        """``(q, position error, orientation error)`` of the first start that already meets
        the target: the (clamped) seed ``q0`` with its errors, else the first such row of
        ``extra`` (clamped; only if its turn joints are within pi of ``q0``); None."""
        pos_tol, ori_tol = self._tols
        if p_err <= pos_tol and o_err <= ori_tol:
            return q0, p_err, o_err
        for row in () if extra is None else extra:
            q, finite, _, _, p, o = self.backend.seed_check(row, T)
            if finite and p <= pos_tol and o <= ori_tol and \
                    np.all(np.abs(q - q0)[self._turns] <= np.pi):
                return q, p, o
        return None

    def _nearest_turn(self, q, seed) -> np.ndarray:
        """``q`` with each turn joint (``far.turn_joints``: continuous, or with a range over
        a whole turn) turned by whole turns to the one nearest ``seed`` within the limits
        (``far.nearest_turn``: within pi of it where the limits allow).

        The same pose (FK is unchanged up to rounding): a robot commanded to
        ``q`` then never spins extra turns. Other joints are left as they are.
        """
        if not self._turns.any():
            return q
        q = np.array(q, dtype=float)
        lo, hi = self.chain.lower, self.chain.upper
        for j in np.flatnonzero(self._turns):
            q[j] = nearest_turn(q[j], seed[j], lo[j], hi[j])
        return q

    def _meets(self, prob: Problem, q, pos_tol, ori_tol) -> bool:
        p_err, o_err = prob.measure(q)
        return bool(p_err <= pos_tol and (self.config.position_only or o_err <= ori_tol))

    def _failure_reason(self, q, budget: Budget) -> str:
        """Why the solve ended unsolved; the joints resting on a limit as a detail."""
        ch = self.chain
        why = budget.spent() or f"cmax reached from the seed and {self.config.restarts} restarts"
        reason = f"{NOT_CONVERGED}: {why} after {budget.used} iterations"
        at = [ch.joint_names[i] for i in range(ch.n)
              if abs(q[i] - ch.lower[i]) <= 1e-9 or abs(q[i] - ch.upper[i]) <= 1e-9]
        return f"{reason}; {AT_LIMITS}: {', '.join(at)}" if at else reason

    def _result(self, q, T, ok, reason, iterations, t0, restarts, clamped,
                prob=None) -> SearchResult:
        q = self.chain.clamp(np.asarray(q, dtype=float))
        assert np.all(np.isfinite(q)), "internal error: non-finite joints"
        if prob is not None:
            p_err, o_err = prob.measure(q)
        elif np.all(np.isfinite(T)):
            T_tip = self.chain.fk(q)[None]
            p_err = float(pe.position_error(T_tip, T)[0])
            o_err = float(pe.orientation_error(T_tip, T)[0])
        else:
            p_err = o_err = math.inf
        q.setflags(write=False)
        return SearchResult(q, bool(ok), p_err, o_err, int(iterations), reason,
                            time.perf_counter() - t0, int(restarts), clamped)
