"""The compiled solve on chains longer than ``block_size``: the block sweeps.

Such a chain is searched block by block, alternating two offset partitions
(``solver._make_sweeps``); the compiled descent runs those sweeps itself
(``fast_kernels._sweep``). Its answers must be the Python loop's exactly, as
on one block (test_core_compiled_descent): same joints, errors, iterations.
"""

import importlib.util

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from blind_search_ik import load_chain
from core_helpers import robot, sample_q, smooth_path, snake
from test_core_compiled_descent import assert_same, assert_same_outcome, solve_three, track_three, trio
from urdf_strategies import serial_chains

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                reason="numba is not installed")
LONG = {"snake12": lambda: robot("snake12"), "snake20": lambda: snake(20)}
CONFIGS = [{}, {"metric": "paper"}, {"position_only": True}, {"pattern_moves": False},
           {"model_steps": False}, {"step_mode": "paper"}]


def test_long_chains_sweep_several_blocks():
    """The compiled descent of a long chain carries both partitions' blocks."""
    for name, n_blocks in (("snake12", 2 + 3), ("snake20", 3 + 4)):
        fast, _, _ = trio(LONG[name]())
        meta = fast.compiled_descent[-1][0]
        assert meta.shape[0] == n_blocks
        assert sorted(set(meta[:, 0].tolist())) == [0, 1]


@pytest.mark.parametrize("name", sorted(LONG))
@pytest.mark.parametrize("extra", CONFIGS)
def test_far_targets_on_long_chains_equal_the_python_loop(name, extra):
    """Far targets from mid-limits on 12 and 20 joints: the loop's answer, exactly."""
    chain = LONG[name]()
    fast, descent, loop = trio(chain, **extra)
    rng = np.random.default_rng(31)
    for _ in range(3):
        T = chain.fk(sample_q(chain, rng))
        a, c = solve_three((fast, descent, loop), T, chain.mid)
        assert_same_outcome(chain, fast.config, chain.mid, T, a, c)


@pytest.mark.parametrize("size", [2, 3, 5])
def test_small_blocks_on_a_7_dof_arm_equal_the_python_loop(size):
    """``block_size`` below the arm's 7 joints (other partitions, odd offsets): the
    loop's answer, exactly."""
    chain = robot("panda")
    fast, descent, loop = trio(chain, block_size=size)
    assert fast.compiled_descent[-1][0].shape[0] > 1
    rng = np.random.default_rng(32)
    for _ in range(3):
        T = chain.fk(sample_q(chain, rng))
        solve_three((fast, descent, loop), T, chain.mid)


@pytest.mark.parametrize("name", sorted(LONG))
def test_tracking_on_long_chains_equals_the_python_loop(name):
    """Tracker along a 1 mm path on 12 and 20 joints: identical answers, all solved."""
    chain = LONG[name]()
    q0, Ts = smooth_path(chain, np.random.default_rng(33), 30)
    assert track_three(trio(chain), q0, Ts) == len(Ts)


@settings(max_examples=15, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(serial_chains(8, 16, 20), st.integers(0, 2 ** 32 - 1))
def test_random_long_chains_give_the_python_loops_outcome(rc, seed):
    """On random chains of 8-16 independent joints (continuous, prismatic, mimic joints),
    far targets from a random seed: the compiled solve gives the loop's answer."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    fast, _, loop = trio(chain, max_iterations=600, restarts=2)
    rng = np.random.default_rng(seed)
    T = chain.fk(sample_q(chain, rng))
    seed_q = sample_q(chain, rng)
    a, c = fast.solve(T, seed_q), loop.solve(T, seed_q)
    assert_same(a, c)
    assert_same_outcome(chain, fast.config, seed_q, T, a, c)
