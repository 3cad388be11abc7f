"""One chunk of a study: its targets solved in seeding rounds, then scored.

A chunk is a run of targets that lie near each other (``spatial_order``). Its rounds:

0. every ``stride``-th target (the anchors) from the chunk's seed;
1. every other target from the answer of its nearest reached anchor (the chunk's seed
   when none is reached);
2. every target still unreached from the answer of its nearest reached target, when
   that is not the seed it had.

Each round is one ``solve_batch``. A chunk depends on nothing but its own job (the
targets, the seed, the settings travel with it), so a study's answers do not depend on
how many workers run its chunks, or where.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from .. import kinematics as kin
from .evaluators import Context, evaluate, fk_errors, make_evaluators

_LOCAL = threading.local()  # each thread's solvers (a solver is not shared by threads)


@dataclass(frozen=True)
class ChunkJob:
    """Everything a worker needs for one chunk (picklable).

    Attributes:
        index: the chunk's number in the study.
        rows: ``(c,)`` the chunk's target indices in the study.
        targets: the chunk's ``Targets`` (``c`` rows, in the order of ``rows``).
        seed: ``(n,)`` the chunk's first seed.
        chain, config: the robot and the solver's settings.
        key: a name of (chain, config) for the workers' solver cache.
        weights: the evaluators' weights; stride: anchors every ``stride`` targets;
        spins: rotations about the tool axis tried for ``free_axis`` targets (>= 1).
        free_axis_goal: solve the ``free_axis`` targets that spin 0 misses as ``free_axis``
            goals (``core.goals``) instead of trying the other spins.
        clearance: the ``ClearanceSpec`` of the ``clearance`` evaluator, or None.
    """

    index: int
    rows: np.ndarray
    targets: object
    seed: np.ndarray
    chain: object
    config: object
    key: str
    weights: dict
    stride: int
    spins: int
    free_axis_goal: bool = False
    clearance: object = None


def spatial_order(points: np.ndarray, cells: int | None = None) -> np.ndarray:
    """``(k,)`` an order of ``points (k, 3)`` in which neighbours come together: cells of
    a grid visited in a boustrophedon (each row and column reversed every other time)."""
    P = np.asarray(points, dtype=float)
    lo, span = P.min(axis=0), np.ptp(P, axis=0)
    cells = cells or max(1, int(round(len(P) ** (1 / 3))))
    h = max(float(span.max()) / cells, 1e-12)
    ix, iy, iz = np.floor((P - lo) / h).astype(np.int64).T
    iy2 = np.where(ix % 2 == 0, iy, -iy)
    iz2 = np.where((ix + iy) % 2 == 0, iz, -iz)
    return np.lexsort((np.arange(len(P)), iz2, iy2, ix))


def solver_for(job: ChunkJob):
    """This thread's solver of ``job.key`` (built once per thread)."""
    from ..search import BlindSearchSolver

    cache = _LOCAL.__dict__.setdefault("solvers", {})
    if job.key not in cache:
        cache[job.key] = BlindSearchSolver(job.chain, job.config)
    return cache[job.key]


def solve_chunk(job: ChunkJob) -> dict:
    """The answers and scores of one chunk: ``{field: (c, ...) array}`` plus ``index``."""
    solver, T = solver_for(job), job.targets
    c, n = len(T), job.chain.n
    out = {"q": np.tile(job.chain.mid, (c, 1)), "success": np.zeros(c, bool),
           "reason": np.full(c, "", object), "iterations": np.zeros(c, np.int64),
           "seed_from": np.full(c, -1, np.int64), "round": np.full(c, -1, np.int64),
           "spin": np.zeros(c, np.int64)}  # round -1: not solved yet
    anchors = np.arange(0, c, max(1, job.stride))
    _round(solver, job, anchors, np.tile(job.seed, (len(anchors), 1)), out)
    rest = np.setdiff1d(np.arange(c), anchors)
    reached = _reached(job, out)
    near = _nearest(T.points, rest, anchors[reached[anchors]])
    _round(solver, job, rest, _seeds(job, out, near), out, near, 1)
    reached = _reached(job, out)
    retry = np.flatnonzero(~reached)
    near = _nearest(T.points, retry, np.flatnonzero(reached))
    new = (near >= 0) & (near != out["seed_from"][retry])
    if np.any(new):
        before = {k: v.copy() for k, v in out.items()}
        rows = retry[new]
        _round(solver, job, rows, _seeds(job, out, near[new]), out, near[new], 2)
        better = _reached(job, out)[rows]
        for k, v in out.items():  # a retry that still misses keeps its first answer
            v[rows[~better]] = before[k][rows[~better]]
    tip = job.chain.fk_batch(out["q"])
    ctx = Context(job.chain, T, out["q"], tip, job.config.etol, _orientation_tol(job))
    out.update(evaluate(ctx, make_evaluators(job.weights, job.clearance),
                        job.weights))
    out["fk_position_error"], out["fk_orientation_error"] = fk_errors(ctx)
    out["seed_from"] = np.where(out["seed_from"] >= 0, job.rows[out["seed_from"]], -1)
    out["reason"] = out["reason"].astype(str)
    out["index"] = job.index
    return out


def _orientation_tol(job: ChunkJob) -> float:
    return np.inf if job.config.position_only else job.config.orientation_tolerance


def _reached(job: ChunkJob, out: dict) -> np.ndarray:
    """``(c,)`` the FK check of the answers so far (rows not yet solved: False)."""
    tip = job.chain.fk_batch(out["q"])
    ctx = Context(job.chain, job.targets, out["q"], tip, job.config.etol, _orientation_tol(job))
    p, o = fk_errors(ctx)
    return (p <= ctx.etol) & (o <= ctx.orientation_tolerance) & (out["round"] >= 0)


def _nearest(points: np.ndarray, rows: np.ndarray, among: np.ndarray) -> np.ndarray:
    """For each of ``rows``, the nearest of ``among`` (by target position; the lower index
    on a tie; never itself), or -1 when ``among`` has no other row."""
    if len(rows) == 0:
        return np.zeros(0, np.int64)
    if len(among) == 0:
        return np.full(len(rows), -1, np.int64)
    d = np.linalg.norm(points[rows, None, :] - points[None, among, :], axis=2)
    d[rows[:, None] == among[None, :]] = np.inf
    best = np.argmin(d, axis=1)
    return np.where(np.isfinite(d[np.arange(len(rows)), best]), among[best], -1)


def _seeds(job: ChunkJob, out: dict, near: np.ndarray) -> np.ndarray:
    return np.where((near >= 0)[:, None], out["q"][np.maximum(near, 0)], job.seed)


def _round(solver, job: ChunkJob, rows, seeds, out: dict, near=None, number: int = 0) -> None:
    """Solve ``rows`` of the chunk from ``seeds (len(rows), n)`` into ``out``; a
    ``free_axis`` target not reached at spin 0 tries the other spins in turn, or is solved
    as a ``free_axis`` goal (``spin`` -1) with ``job.free_axis_goal``."""
    if len(rows) == 0:
        return
    out["seed_from"][rows] = -1 if near is None else near
    out["round"][rows] = number
    T, todo = job.targets, np.asarray(rows)  # sorted: the seeds of ``todo`` found by search
    spins = job.spins if T.kind == "free_axis" else 1
    for s in range(spins):
        R_tip_spin = np.eye(4)
        R_tip_spin[:3, :3] = kin.rotvec_to_matrix(T.tool_axis * (2 * np.pi * s / spins))
        b = solver.solve_batch(T.T_base_target[todo] @ R_tip_spin,
                               seeds[np.searchsorted(rows, todo)] if s else seeds, threads=1)
        out["q"][todo], out["success"][todo], out["reason"][todo] = b.q, b.success, b.reason
        out["iterations"][todo] = (out["iterations"][todo] if s else 0) + b.iterations
        out["spin"][todo] = s
        todo = todo[~_reached(job, out)[todo]]
        if len(todo) == 0:
            return
        if s == 0 and job.free_axis_goal and T.kind == "free_axis":
            _goal_rows(solver, job, todo, out["q"][todo].copy(), out)  # from the spin-0 answers
            return


def _goal_rows(solver, job: ChunkJob, todo, seeds, out: dict) -> None:
    """Rows ``todo`` solved one by one as ``free_axis`` goals (the tip on the point, its
    tool axis along the target's), with the solver's tolerances."""
    from ..goals import Goal
    from ..goals.spec import build_term

    T, cfg = job.targets, job.config
    for i, seed in zip(todo, seeds):
        goal = Goal([build_term("free_axis", target=T.T_base_target[i], axis=T.tool_axis,
                                position_tolerance=cfg.etol,
                                orientation_tolerance=cfg.orientation_tolerance)])
        r = solver.solve(goal, seed)
        out["q"][i], out["success"][i], out["reason"][i] = r.q, r.success, r.reason
        out["iterations"][i] += r.iterations
        out["spin"][i] = -1
