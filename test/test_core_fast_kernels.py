"""The compiled kernels (``SearchConfig.kernel = "numba"``) compute what the numpy path does.

Everything but the fallback test needs numba and is skipped without it. The
first run on a machine compiles the kernels (seconds); later runs load them
from ``blind_search_ik/__pycache__``.
"""

import importlib.util
import sys
import warnings

import numpy as np
import pytest

import blind_search_ik.core.search
from blind_search_ik import BlindSearchSolver, Chain, SearchConfig, Tracker, load_chain
from blind_search_ik.core.search.backend import (NumbaBackend, NumpyBackend, compiled_kernels,
                                                 make_backend)
from blind_search_ik.core.search.grid import BlockGrid
from blind_search_ik.core.robots import ROBOTS
from core_helpers import MIMIC_ARM, ORI_TOL, POS_TOL, UNTIMED, robot, sample_q, smooth_path

needs_numba = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                 reason="numba is not installed (pip install numba); "
                                        "kernel 'numba' then runs the numpy path")

CHAINS = {name: (lambda name=name: robot(name)) for name in ROBOTS}
CHAINS["mimic_arm"] = lambda: load_chain(MIMIC_ARM, "base", "tip")


def fast():
    return compiled_kernels("numba")


def blocks(chain):
    """The whole chain, or for a long chain the blocks the solver uses plus one in the middle."""
    n = chain.n
    return [range(n)] if n <= 7 else [range(0, 7), range(7, n), range(3, 10), range(5, 6)]


@needs_numba
@pytest.mark.parametrize("name", sorted(CHAINS))
def test_fk_equals_the_numpy_fk_on_every_robot(name):
    """Compiled FK of 64 random configurations (and mid-limits) equals Chain.fk_batch to 1e-12."""
    chain, fk = CHAINS[name](), fast()
    qs = np.vstack([chain.mid[None], sample_q(chain, np.random.default_rng(1), 64)])
    np.testing.assert_allclose(fk.fk_batch(*fk.chain_arrays(chain), qs), chain.fk_batch(qs),
                               rtol=0, atol=1e-12)


@needs_numba
@pytest.mark.parametrize("name", ["ur5", "gantry", "mimic_arm"])
@pytest.mark.parametrize("extra", [{}, {"metric": "paper"}, {"position_only": True},
                                   {"posture_weight": 0.2, "displacement_weight": 0.1}])
def test_problem_evaluate_and_measure_equal_numpy(name, extra):
    """Problem.evaluate (errors and tip poses) and measure agree between the kernels to 1e-12."""
    chain = CHAINS[name]()
    rng = np.random.default_rng(2)
    T, q0 = chain.fk(sample_q(chain, rng)), sample_q(chain, rng)
    solvers = [BlindSearchSolver(chain, SearchConfig(kernel=k, **extra))
               for k in ("numpy", "numba")]
    assert [s.backend.name for s in solvers] == ["numpy", "numba"]
    probs = [s._problem(T, q0) for s in solvers]
    qs = sample_q(chain, rng, 18)
    (e0, T0), (e1, T1) = (p.evaluate(qs) for p in probs)
    np.testing.assert_allclose(e1, e0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(T1, T0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(T0, chain.fk_batch(qs), rtol=0, atol=1e-12)
    for q in qs[:4]:
        np.testing.assert_allclose(probs[1].measure(q), probs[0].measure(q), rtol=0, atol=1e-12)


@needs_numba
@pytest.mark.parametrize("name", sorted(CHAINS))
@pytest.mark.parametrize("paper,w_ang,reg", [(False, 1.0, False), (True, 1.0, False),
                                             (False, 0.0, False), (False, 1.0, True)])
def test_grid_search_equals_numpy(name, paper, w_ang, reg):
    """Same best combination (identical joints), its error within 1e-12 and the same model
    step (to 1e-8: it solves a small linear system) on random inputs, clamped ones included."""
    chain = CHAINS[name]()
    rng = np.random.default_rng(3)
    ref = sample_q(chain, rng)
    regulariser = (lambda v, x: 0.3 * (x - ref[v]) ** 2) if reg else None
    for block in blocks(chain):
        grid = BlockGrid(chain, block)
        backends = NumpyBackend(chain), NumbaBackend(chain, fast())
        for trial in range(8):
            q = sample_q(chain, rng)
            if trial == 0:  # at the limits: clamped test values, joints held by the model
                q = np.where(np.arange(chain.n) % 2 == 0, chain.upper, chain.lower)
                q = np.where(np.isfinite(q), q, 0.0)
            T, step = chain.fk(sample_q(chain, rng)), rng.uniform(0.01, 0.4, chain.n)
            a, b = (be.block_search(grid, q, step, T, 0.7, w_ang, paper, regulariser, True)
                    for be in backends)
            assert np.array_equal(a[0], b[0])
            assert abs(a[1] - b[1]) <= 1e-12
            assert (a[2] is None) == (b[2] is None)
            if a[2] is not None:
                np.testing.assert_allclose(b[2], a[2], rtol=0, atol=1e-8)


@needs_numba
@pytest.mark.parametrize("name", sorted(CHAINS))
def test_solves_equal_numpy_without_model_steps(name):
    """Without the model step a solve from a nearby seed takes the same iterations and ends
    at the same joints (1e-9) with either kernel."""
    chain = CHAINS[name]()
    rng = np.random.default_rng(4)
    solvers = [BlindSearchSolver(chain, SearchConfig(kernel=k, model_steps=False,
                                                     timeout=UNTIMED))
               for k in ("numpy", "numba")]
    for _ in range(8):
        q = sample_q(chain, rng, margin=0.1)
        T, seed = chain.fk(q), chain.clamp(q + rng.normal(size=chain.n) * 2e-3)
        a, b = (s.solve(T, seed) for s in solvers)
        assert (a.success, a.iterations) == (b.success, b.iterations)
        np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-9)


@needs_numba
@pytest.mark.parametrize("name", ["ur5", "panda", "gantry", "paper_leg", "mimic_arm"])
def test_default_solves_succeed_alike(name):
    """With the model step (on by default) both kernels solve the same far targets and follow
    the same path; every answer meets the tolerances by FK.

    The joints are not compared: the model step solves a linear system that is ill-conditioned
    on redundant chains, so rounding-level differences in the grid's errors move its answer
    along the poorly determined directions (up to about 1e-4 rad here), and the paths part.
    """
    chain = CHAINS[name]()
    rng = np.random.default_rng(5)
    cfgs = [SearchConfig(kernel=k, timeout=UNTIMED) for k in ("numpy", "numba")]
    for _ in range(4):
        T = chain.fk(sample_q(chain, rng))
        a, b = (BlindSearchSolver(chain, c).solve(T, chain.mid) for c in cfgs)
        assert a.success and b.success
        assert b.position_error <= POS_TOL and b.orientation_error <= ORI_TOL
    q0, targets = smooth_path(chain, rng, 15)
    trackers, seeds = [Tracker(BlindSearchSolver(chain, c)) for c in cfgs], [q0, q0]
    for T in targets:
        a, b = (t.solve(T, s) for t, s in zip(trackers, seeds))
        assert a.success and b.success
        assert np.linalg.norm(chain.fk(b.q)[:3, 3] - T[:3, 3]) <= POS_TOL
        seeds = [a.q, b.q]


@needs_numba
def test_kernels_keep_one_compiled_version_for_any_input_layout():
    """Read-only, non-contiguous, float32 and int inputs are converted, not compiled anew."""
    chain = robot("ur5")
    fk = fast()
    fk.warm_up()
    solver = BlindSearchSolver(chain, SearchConfig(kernel="numba", timeout=UNTIMED))
    T = np.asfortranarray(chain.fk(chain.mid + 0.1))
    T.setflags(write=False)
    seed = chain.mid.copy()
    seed.setflags(write=False)
    assert solver.solve(T, seed).success
    assert solver.solve(T.astype(np.float32), np.zeros(chain.n, dtype=int)).iterations > 0
    solver.backend.block_search(BlockGrid(chain, range(chain.n)), seed,
                                np.full(2 * chain.n, 0.1)[::2], T, 1.0, 1.0, False, None, True)
    solver._problem(T, seed).evaluate(np.zeros((3, 2 * chain.n))[:, ::2])
    for kernel in (fk.grid_search, fk.evaluate, fk.fk_batch, fk.pose_errors):
        assert len(kernel.signatures) == 1, kernel.signatures


@needs_numba
def test_auto_picks_numba_when_it_imports():
    """kernel 'auto' and 'numba' give the compiled kernels, 'numpy' none."""
    assert compiled_kernels("auto") is compiled_kernels("numba") is not None
    assert compiled_kernels("numpy") is None
    chain = robot("ur5")
    assert [make_backend(chain, k).name for k in ("auto", "numba", "numpy")] == \
        ["numba", "numba", "numpy"]


def test_kernel_choice_is_validated():
    """An unknown kernel name is rejected, naming the choices."""
    with pytest.raises(ValueError, match="numpy"):
        SearchConfig(kernel="cuda")


def test_without_numba_kernel_numba_runs_the_numpy_path_silently(monkeypatch):
    """With numba missing, 'numba' and 'auto' fall back to numpy without a warning."""
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba -> ImportError
    monkeypatch.delitem(sys.modules, "blind_search_ik.core.search.fast_kernels", raising=False)
    monkeypatch.delattr(blind_search_ik.core.search, "fast_kernels", raising=False)
    compiled_kernels.cache_clear()
    try:
        chain = robot("ur5")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            for kernel in ("numba", "auto"):
                assert compiled_kernels(kernel) is None
                solver = BlindSearchSolver(chain, SearchConfig(kernel=kernel, timeout=UNTIMED))
                assert solver.backend.name == "numpy"
                result = solver.solve(chain.fk(chain.mid + 0.2), chain.mid)
                assert result.success
    finally:
        compiled_kernels.cache_clear()


@needs_numba
def test_a_numba_older_than_the_oldest_tested_runs_the_numpy_kernels(monkeypatch):
    """numba 0.58 (older than MIN_NUMBA): compiled_kernels says why in a RuntimeWarning and
    returns None, so the solver runs the numpy kernels; a tested version gives the kernels."""
    import numba

    from blind_search_ik.core.search import backend
    assert backend.numba_problem("0.68.1") == backend.numba_problem("0.59.0rc1") == ""
    assert "0.58.1 is older than 0.59" in backend.numba_problem("0.58.1")
    assert "not understood" in backend.numba_problem("dev")
    monkeypatch.setattr(numba, "__version__", "0.58.1")
    with pytest.warns(RuntimeWarning, match="0.58.1 is older than 0.59"):
        assert backend.compiled_kernels.__wrapped__("auto") is None
    monkeypatch.setattr(numba, "__version__", "0.68.1")
    assert backend.compiled_kernels.__wrapped__("numba") is not None
