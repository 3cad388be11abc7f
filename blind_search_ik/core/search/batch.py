"""Many targets at once: ``BlindSearchSolver.solve_batch``, over a pool of threads.

Each thread owns a copy of the solver (its backend keeps per-block caches)
and solves a contiguous chunk of the targets with the very same ``solve``, so
every row equals what ``solve(targets[i], seeds[i])`` returns alone (with the
iteration budget; a time budget that runs out depends on the machine's load).
The numba kernels release the GIL (``nogil=True``), so the threads overlap
wherever a solve is inside a kernel; the Python between kernels still takes
turns.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np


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
    results = [None] * k

    def run(worker, rows):
        for i in rows:
            results[i] = worker.solve(T[i], None if S is None else S[i])

    chunks = np.array_split(np.arange(k), threads)
    if threads == 1:
        run(solver, chunks[0])
    else:
        workers = [solver] + [type(solver)(solver.chain, solver.config, solver.q_preferred)
                              for _ in range(threads - 1)]
        with ThreadPoolExecutor(max_workers=threads) as pool:
            for f in [pool.submit(run, w, c) for w, c in zip(workers, chunks)]:
                f.result()
    return BatchResult(
        q=np.array([r.q for r in results]).reshape(k, n),
        success=np.array([r.success for r in results], dtype=bool),
        position_error=np.array([r.position_error for r in results], dtype=float),
        orientation_error=np.array([r.orientation_error for r in results], dtype=float),
        iterations=np.array([r.iterations for r in results], dtype=np.int64),
        reason=np.array([r.reason for r in results], dtype=str),
        restarts=np.array([r.restarts for r in results], dtype=np.int64),
        seed_clamped=np.array([r.seed_clamped for r in results], dtype=bool),
        solve_time=np.array([r.solve_time for r in results], dtype=float))
