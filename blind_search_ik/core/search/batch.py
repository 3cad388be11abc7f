"""Many targets at once: ``BlindSearchSolver.solve_batch``, over a pool of threads.

Each thread owns a copy of the solver (its backend keeps per-block caches)
and solves contiguous chunks of the targets, taking the next chunk when it is
free, with the very same ``solve``, so
every row equals what ``solve(targets[i], seeds[i])`` returns alone (with the
iteration budget; a time budget that runs out depends on the machine's load).
The numba kernels release the GIL (``nogil=True``), so the threads overlap
wherever a solve is inside a kernel; the Python between kernels still takes
turns.
"""

from __future__ import annotations

import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

CHUNKS_PER_THREAD = 8  # work items per thread of a batch (a free thread takes the next)


@dataclass(frozen=True)
class BatchResult:
    """The outcomes of ``k`` solves as arrays, row ``i`` for target ``i``.

    Attributes:
        q: ``(k, n)`` joints (finite, within the limits).
        success: ``(k,)`` bool.
        position_error: ``(k,)`` [m].
        orientation_error: ``(k,)`` [rad].
        iterations: ``(k,)`` int.
        reason: ``(k,)`` str, as ``SearchResult.reason``.
        restarts: ``(k,)`` int.
        seed_clamped: ``(k,)`` bool.
        solve_time: ``(k,)`` wall time of each solve [s].
    """

    q: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    iterations: np.ndarray
    reason: np.ndarray
    restarts: np.ndarray
    seed_clamped: np.ndarray
    solve_time: np.ndarray

    def __len__(self) -> int:
        return len(self.success)


def default_threads() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def check_batch(targets, seeds, n: int):
    """``targets (k, 4, 4)`` and ``seeds`` (``(k, n)``, ``(n,)`` or None) as float arrays.

    Returns:
        ``(targets (k, 4, 4), seeds (k, n) or None)``.

    Raises:
        ValueError: for wrong shapes (a NaN target is not an error: its row fails).
    """
    T = np.asarray(targets, dtype=float)
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise ValueError(f"targets: expected shape (k, 4, 4), got {T.shape}")
    if seeds is None:
        return T, None
    S = np.asarray(seeds, dtype=float)
    if S.shape == (n,):
        S = np.broadcast_to(S, (len(T), n))
    if S.shape != (len(T), n):
        raise ValueError(f"seeds: expected shape ({len(T)}, {n}) or ({n},), got {S.shape}")
    return T, S


def solve_batch(solver, targets, seeds=None, threads=None) -> BatchResult:
    """Solve ``targets[i]`` from ``seeds[i]`` for every ``i``; see the module docstring.

    Args:
        solver: a ``BlindSearchSolver`` (not changed; each thread uses a copy).
        targets: ``(k, 4, 4)`` target poses in the base frame.
        seeds: ``(k, n)`` one seed per target, ``(n,)`` one for all, or None (mid-limits).
        threads: worker threads; None: every core this process may use. At most ``k``.

    Returns:
        A :class:`BatchResult`.

    Raises:
        ValueError: for wrong shapes, a NaN seed, or ``threads < 1``.
    """
    n = solver.chain.n
    T, S = check_batch(targets, seeds, n)
    k = len(T)
    threads = default_threads() if threads is None else int(threads)
    if threads < 1:
        raise ValueError(f"threads must be at least 1, got {threads}")
    threads = max(1, min(threads, k))
    if S is not None:  # every seed checked before any work starts
        bad = np.flatnonzero(~np.all(np.isfinite(S), axis=1))
        if len(bad):
            raise ValueError(f"seeds: row {int(bad[0])} contains NaN or inf")
    out = _Rows(k, n)

    def run(worker, rows):
        if worker.compiled_solve is not None and worker.compiled_descent is not None:
            _run_compiled(worker, T, S, rows, out)
            return
        for i in rows:
            out.put(i, worker.solve(T[i], None if S is None else S[i]))

    if threads == 1:
        run(solver, np.arange(k))
        return out.result()
    # Many small chunks, taken in turn by whichever thread is free: far targets differ
    # in cost by 100x (restarts), so one fixed chunk per thread leaves a core idle.
    chunks = iter(np.array_split(np.arange(k), min(k, threads * CHUNKS_PER_THREAD)))
    lock = threading.Lock()

    def drain(worker):
        while True:
            with lock:
                rows = next(chunks, None)
            if rows is None:
                return
            run(worker, rows)

    workers = [solver] + [type(solver)(solver.chain, solver.config, solver.q_preferred)
                          for _ in range(threads - 1)]
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for f in [pool.submit(drain, w) for w in workers]:
            f.result()
    return out.result()


class _Rows:
    """The arrays of a :class:`BatchResult`, filled row by row (by any thread)."""

    def __init__(self, k: int, n: int):
        self.q = np.empty((k, n))
        self.success, self.clamped = np.zeros(k, bool), np.zeros(k, bool)
        self.p, self.o, self.time = np.empty(k), np.empty(k), np.empty(k)
        self.iterations, self.restarts = np.zeros(k, np.int64), np.zeros(k, np.int64)
        self.reason = [""] * k

    def put(self, i: int, r) -> None:
        """Row ``i`` from a ``SearchResult``."""
        self.q[i], self.success[i], self.p[i], self.o[i] = r.q, r.success, r.position_error, \
            r.orientation_error
        self.iterations[i], self.reason[i], self.restarts[i] = r.iterations, r.reason, r.restarts
        self.clamped[i], self.time[i] = r.seed_clamped, r.solve_time

    def result(self) -> BatchResult:
        return BatchResult(q=self.q, success=self.success, position_error=self.p,
                           orientation_error=self.o, iterations=self.iterations,
                           reason=np.array(self.reason, dtype=str), restarts=self.restarts,
                           seed_clamped=self.clamped, solve_time=self.time)


def _run_compiled(worker, T, S, rows, out: _Rows) -> None:
    """Rows ``rows`` in one compiled call (``fast_solve.solve_many``, without the GIL);
    the rows that need restarts (or a failure reason) continue as ``solve`` would.

    A row solved inside that call gets the call's mean time per row as ``solve_time``;
    a continued row's time budget runs from the moment it continues.
    """
    from ..result import CONVERGED
    from .backend import c64
    from .compiled import resume
    fast, fb, ib = worker.compiled_solve
    rows = np.asarray(rows)
    if not len(rows):
        return
    Ts = np.ascontiguousarray(T[rows], dtype=np.float64)
    Q = np.ascontiguousarray(np.broadcast_to(worker._mid, (len(rows), worker.chain.n))
                             if S is None else S[rows], dtype=np.float64)
    t0 = time.perf_counter()
    res = fast.solve_many(fb, ib, Q, Ts, worker.config.max_iterations)
    dt = (time.perf_counter() - t0) / len(rows)
    codes, _, _, used, _, clamped, q_out, p, o, met = res
    done = (codes == fast.MET_BY_SEED) | (met & (codes == fast.SEARCHED))
    i_done = rows[done]
    out.q[i_done], out.success[i_done] = q_out[done], True
    out.p[i_done], out.o[i_done], out.iterations[i_done] = p[done], o[done], used[done]
    out.clamped[i_done], out.time[i_done] = clamped[done], dt
    for i in i_done:
        out.reason[i] = CONVERGED
    for j in np.flatnonzero(~done):
        row = tuple(x[j].copy() if isinstance(x[j], np.ndarray) else x[j] for x in res)
        out.put(rows[j], resume(worker, fast, fb, ib, c64(Ts[j].copy()), Q[j], row,
                                time.perf_counter()))
