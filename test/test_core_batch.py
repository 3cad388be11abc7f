"""solve_batch: every row equals solve on the same target and seed, on one thread or several."""

import threading

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.search import batch as batch_module
from blind_search_ik.core.search.batch import BatchResult
from core_helpers import robot, sample_q

CONFIG = SearchConfig(timeout=3600.0)  # bounded by iterations only: rows are reproducible


def targets_and_seeds(chain, rng, k):
    """Reachable targets (near and far from their seeds), a NaN target, one out of reach."""
    qs = sample_q(chain, rng, k)
    T = chain.fk_batch(qs)
    spread = np.where(np.arange(k) % 2, 0.02, 1.0)[:, None]  # odd rows near, even rows far
    seeds = chain.clamp(qs + rng.normal(size=qs.shape) * spread)
    T[3, 0, 3] = np.nan
    T[5] = make_transform(np.eye(3), [9.0, 0.0, 0.0])
    return T, seeds


def assert_rows_equal_solve(solver, batch, T, seeds):
    for i in range(len(T)):
        r = solver.solve(T[i], None if seeds is None else (seeds if seeds.ndim == 1 else seeds[i]))
        np.testing.assert_array_equal(batch.q[i], r.q)
        assert batch.success[i] == r.success
        assert batch.position_error[i] == r.position_error
        assert batch.orientation_error[i] == r.orientation_error
        assert batch.iterations[i] == r.iterations
        assert batch.reason[i] == r.reason
        assert batch.restarts[i] == r.restarts
        assert batch.seed_clamped[i] == r.seed_clamped


@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_batch_rows_equal_solve(threads, kernel):
    chain = robot("ur5")
    solver = BlindSearchSolver(chain, CONFIG.replace(kernel=kernel))
    T, seeds = targets_and_seeds(chain, np.random.default_rng(5), 10 if kernel == "numba" else 7)
    batch = solver.solve_batch(T, seeds, threads=threads)
    assert isinstance(batch, BatchResult) and len(batch) == len(T)
    assert batch.q.shape == (len(T), chain.n) and batch.success.dtype == bool
    assert not batch.success[3] and batch.reason[3].startswith("invalid target")
    assert not batch.success[5] and batch.reason[5].startswith("out of reach")
    assert batch.success[[0, 1, 2, 4, 6]].all()
    assert_rows_equal_solve(solver, batch, T, seeds)


def test_one_seed_for_all_and_no_seed():
    chain = robot("panda")
    solver = BlindSearchSolver(chain, CONFIG)
    T = chain.fk_batch(sample_q(chain, np.random.default_rng(6), 4))
    seed = chain.mid + 0.1
    assert_rows_equal_solve(solver, solver.solve_batch(T, seed, threads=2), T, seed)
    assert_rows_equal_solve(solver, solver.solve_batch(T, None, threads=2), T, None)


def test_the_batch_does_not_change_the_solver_and_repeats_exactly():
    chain = robot("ur5")
    solver = BlindSearchSolver(chain, CONFIG)
    T, seeds = targets_and_seeds(chain, np.random.default_rng(7), 8)
    a = solver.solve_batch(T, seeds, threads=2)
    b = solver.solve_batch(T, seeds, threads=1)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.iterations, b.iterations)


@pytest.mark.parametrize("targets,seeds,match", [
    (np.zeros((2, 3, 4)), None, r"targets: expected shape \(k, 4, 4\)"),
    (np.zeros((4, 4)), None, r"targets: expected shape \(k, 4, 4\)"),
    (np.tile(np.eye(4), (2, 1, 1)), np.zeros((3, 6)), r"seeds: expected shape \(2, 6\) or \(6,\)"),
    (np.tile(np.eye(4), (2, 1, 1)), np.zeros(5), r"seeds: expected shape \(2, 6\) or \(6,\)"),
    (np.tile(np.eye(4), (2, 1, 1)), np.array([[0.0] * 6, [0.0] * 5 + [np.nan]]),
     "seeds: row 1 contains NaN or inf"),
])
def test_wrong_shapes_are_value_errors(targets, seeds, match):
    solver = BlindSearchSolver(robot("ur5"), CONFIG)
    with pytest.raises(ValueError, match=match):
        solver.solve_batch(targets, seeds)


def test_threads_must_be_positive():
    solver = BlindSearchSolver(robot("ur5"), CONFIG)
    with pytest.raises(ValueError, match="threads must be at least 1, got 0"):
        solver.solve_batch(np.tile(np.eye(4), (2, 1, 1)), None, threads=0)


def test_the_compiled_kernels_release_the_gil():
    """nogil on every numba kernel, so batch threads can overlap inside them."""
    pytest.importorskip("numba")
    from blind_search_ik.core.search import fast_kernels, fast_solve

    for module, count in ((fast_kernels, 20), (fast_solve, 24)):
        kernels = [getattr(module, name) for name in dir(module)]
        kernels = [k for k in kernels if hasattr(k, "targetoptions")
                   and k.__module__ == module.__name__]
        assert len(kernels) == count
        assert all(k.targetoptions.get("nogil") is True for k in kernels)


def test_the_batch_solves_its_rows_in_one_compiled_call(monkeypatch):
    """With the compiled solve, rows met on the first attempt never go through ``solve``
    (one nogil call per chunk); the rows are still those of ``solve``."""
    pytest.importorskip("numba")
    chain = robot("panda")
    solver = BlindSearchSolver(chain, CONFIG)
    qs = sample_q(chain, np.random.default_rng(8), 6)
    T, seeds = chain.fk_batch(qs), qs + 0.01
    expected = [solver.solve(T[i], seeds[i]) for i in range(len(T))]
    assert all(r.success and r.restarts == 0 for r in expected)
    monkeypatch.setattr(BlindSearchSolver, "solve", lambda *a, **k: 1 / 0)
    batch = solver.solve_batch(T, seeds, threads=2)
    for i, r in enumerate(expected):
        np.testing.assert_array_equal(batch.q[i], r.q)
        assert (batch.iterations[i], batch.reason[i]) == (r.iterations, r.reason)


def test_a_free_thread_takes_the_next_chunk(monkeypatch):
    """While one thread is held on the chunk of row 0, the other thread solves every
    other row: the batch hands out small chunks to whichever thread is free, so one
    costly chunk (a far target with restarts) does not leave a core idle."""
    pytest.importorskip("numba")
    chain = robot("ur5")
    solver = BlindSearchSolver(chain, CONFIG)
    qs = sample_q(chain, np.random.default_rng(9), 16)
    T, seeds = chain.fk_batch(qs), qs + 0.01
    real, solved, rest_done, held = batch_module._run_compiled, [], threading.Event(), []

    def run(worker, T_, S_, rows, out):
        if rows[0] == 0:
            held.append(rest_done.wait(10.0))  # released once rows 1-15 are solved
        real(worker, T_, S_, rows, out)
        if rows[0] != 0:
            solved.extend(rows.tolist())
            if sorted(solved) == list(range(1, 16)):
                rest_done.set()

    monkeypatch.setattr(batch_module, "_run_compiled", run)
    batch = solver.solve_batch(T, seeds, threads=2)
    assert held == [True]
    assert sorted(solved) == list(range(1, 16))
    assert_rows_equal_solve(solver, batch, T, seeds)
