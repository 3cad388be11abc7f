"""The descent in one compiled call (numba) equals the Python loop of solver._descend.

Both run the same numba kernels (grid search, FK, errors) in the same order, so
the answers are identical, not just close: same joints, errors, iterations and
restarts. The numpy backend stays the readable reference (test_fast_kernels
compares it with numba).
"""

import importlib.util

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig, Tracker, load_chain
from core_helpers import MIMIC_ARM, robot, sample_q, smooth_path, snake

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                reason="numba is not installed")
FIELDS = ("success", "position_error", "orientation_error", "iterations", "reason", "restarts",
          "seed_clamped")
CHAINS = {"ur5": lambda: robot("ur5"), "panda": lambda: robot("panda"),
          "gantry": lambda: robot("gantry"), "paper_leg": lambda: robot("paper_leg"),
          "mimic_arm": lambda: load_chain(MIMIC_ARM, "base", "tip")}


def pair(chain, **extra):
    cfg = SearchConfig(kernel="numba", timeout=3600.0, **extra)
    fast, loop = BlindSearchSolver(chain, cfg), BlindSearchSolver(chain, cfg)
    assert fast.compiled_descent is not None
    loop.compiled_descent = None
    return fast, loop


def assert_same(a, b):
    np.testing.assert_array_equal(a.q, b.q)
    assert [getattr(a, f) for f in FIELDS] == [getattr(b, f) for f in FIELDS]


@pytest.mark.parametrize("name", sorted(CHAINS))
@pytest.mark.parametrize("extra", [{}, {"metric": "paper"}, {"position_only": True},
                                   {"step_mode": "paper"}, {"pattern_moves": False},
                                   {"model_steps": False}])
def test_far_targets_equal_the_python_loop(name, extra):
    chain = CHAINS[name]()
    if name == "paper_leg":
        extra = {**extra, "position_only": True}
    fast, loop = pair(chain, **extra)
    rng = np.random.default_rng(21)
    for _ in range(4):
        T = chain.fk(sample_q(chain, rng))
        assert_same(fast.solve(T, chain.mid), loop.solve(T, chain.mid))


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_tracking_equals_the_python_loop(name):
    chain = CHAINS[name]()
    fast, loop = pair(chain)
    q0, Ts = smooth_path(chain, np.random.default_rng(22), 40)
    tf, tl, solved = Tracker(fast), Tracker(loop), 0
    for T in Ts:
        a, b = tf.solve(T, q0 if T is Ts[0] else None), tl.solve(T, q0 if T is Ts[0] else None)
        assert_same(a, b)
        solved += a.success
    assert solved == len(Ts)


def test_iteration_budget_and_failure_equal_the_python_loop():
    chain = robot("ur5")
    for extra in ({"max_iterations": 7}, {"cmax": 3, "restarts": 2}):
        fast, loop = pair(chain, **extra)
        T = chain.fk(sample_q(chain, np.random.default_rng(23)))
        a, b = fast.solve(T, chain.mid), loop.solve(T, chain.mid)
        assert_same(a, b)
        assert not a.success


def test_it_is_used_only_where_it_applies():
    assert BlindSearchSolver(snake(12), SearchConfig(kernel="numba")).compiled_descent is None
    assert BlindSearchSolver(robot("ur5"), SearchConfig(kernel="numpy")).compiled_descent is None
    # posture terms: the Python loop (prob.reg is set), still the same answer as before
    fast, loop = pair(robot("panda"), posture_weight=0.2)
    T = robot("panda").fk(sample_q(robot("panda"), np.random.default_rng(24)))
    assert_same(fast.solve(T, robot("panda").mid), loop.solve(T, robot("panda").mid))
