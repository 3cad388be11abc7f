"""The compiled paths (numba) against the Python loops of the solver.

Three ways to run one solve with the numba kernels:

* ``fast``: the compiled solve (``fast_solve``: seed checks, attempts,
  resume, restarts and the continuous-joint turn in compiled calls);
* ``descent``: the solver's Python methods around one compiled call per
  descent (``fast_kernels.descend``);
* ``loop``: the Python loop of ``solver._descend`` (the reference).

All three run the same numba kernels (FK, grid search, errors, waypoints)
in the same order, so the answers are identical, not just close: same
joints, errors, iterations and restarts. The numpy backend stays the
readable reference (test_core_fast_kernels compares it with numba).
"""

import importlib.util

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from blind_search_ik import BlindSearchSolver, SearchConfig, Tracker, load_chain
from core_helpers import MIMIC_ARM, assert_within_limits, robot, sample_q, smooth_path, snake
from urdf_strategies import serial_chains

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                reason="numba is not installed")
FIELDS = ("success", "position_error", "orientation_error", "iterations", "reason", "restarts",
          "seed_clamped")
CHAINS = {"ur5": lambda: robot("ur5"), "panda": lambda: robot("panda"),
          "gantry": lambda: robot("gantry"), "paper_leg": lambda: robot("paper_leg"),
          "mimic_arm": lambda: load_chain(MIMIC_ARM, "base", "tip")}
CONFIGS = [{}, {"metric": "paper"}, {"position_only": True}, {"step_mode": "paper"},
           {"pattern_moves": False}, {"model_steps": False},
           {"max_step": 0.2, "max_rotation_step": 0.8}]  # far targets in increments


def trio(chain, **extra):
    """``(fast, descent, loop)`` solvers of one configuration (iteration budget only)."""
    cfg = SearchConfig(kernel="numba", timeout=3600.0, **extra)
    fast, descent, loop = (BlindSearchSolver(chain, cfg) for _ in range(3))
    assert fast.compiled_solve is not None and fast.compiled_descent is not None
    descent.compiled_solve = None
    loop.compiled_descent = None
    return fast, descent, loop


def assert_same(a, b):
    np.testing.assert_array_equal(a.q, b.q)
    assert [getattr(a, f) for f in FIELDS] == [getattr(b, f) for f in FIELDS]


def solve_three(solvers, T, seed):
    """``solve(T, seed)`` on each of ``(fast, descent, loop)``; asserts the first two give the
    loop's answer exactly, and returns the fast and the loop answers."""
    a, b, c = (s.solve(T, seed) for s in solvers)
    assert_same(a, c)
    assert_same(b, c)
    return a, c


def track_three(solvers, q0, Ts) -> int:
    """``Tracker`` on each of ``(fast, descent, loop)`` along ``Ts`` from ``q0``; asserts
    identical answers at every pose, and returns how many the fast one solved."""
    trackers, solved = [Tracker(s) for s in solvers], 0
    for T in Ts:
        a, b, c = (t.solve(T, q0 if T is Ts[0] else None) for t in trackers)
        assert_same(a, c)
        assert_same(b, c)
        solved += a.success
    return solved


def assert_same_outcome(chain, cfg, seed, T, a, b):
    """Both succeed or both fail; a success meets the tolerances; every answer is within
    the limits and turns each continuous joint to within pi of the seed."""
    assert a.success == b.success, (a, b)
    for r in (a, b):
        assert_within_limits(chain, r.q)
        turns = r.q[fast_turns(chain)] - np.clip(seed, chain.lower, chain.upper)[
            fast_turns(chain)]
        assert np.all(np.abs(turns) <= np.pi + 1e-9)
        if r.success:
            assert r.position_error <= cfg.etol
            assert cfg.position_only or r.orientation_error <= cfg.orientation_tolerance
            T_tip = chain.fk(r.q)
            assert np.linalg.norm(T_tip[:3, 3] - T[:3, 3]) <= cfg.etol * (1 + 1e-6)


def fast_turns(chain):
    return BlindSearchSolver(chain, SearchConfig(kernel="numpy"))._turns


@pytest.mark.parametrize("name", sorted(CHAINS))
@pytest.mark.parametrize("extra", CONFIGS)
def test_far_targets_equal_the_python_loop(name, extra):
    """Far targets from mid-limits: the loop's answer, exactly, and a valid one."""
    chain = CHAINS[name]()
    if name == "paper_leg":
        extra = {**extra, "position_only": True}
    fast, descent, loop = trio(chain, **extra)
    rng = np.random.default_rng(21)
    for _ in range(4):
        T = chain.fk(sample_q(chain, rng))
        a, c = solve_three((fast, descent, loop), T, chain.mid)
        assert_same_outcome(chain, fast.config, chain.mid, T, a, c)


@pytest.mark.parametrize("name", ["ur5", "panda", "mimic_arm"])
def test_tracking_equals_the_python_loop(name):
    """Along a smooth path (no waypoints) Tracker gives identical answers on all three."""
    chain = CHAINS[name]()
    q0, Ts = smooth_path(chain, np.random.default_rng(22), 40)
    assert track_three(trio(chain), q0, Ts) == len(Ts)


def test_stateless_tracking_equals_the_python_loop():
    """``solve(T, q_prev)`` along a path: identical answers, compiled or not."""
    chain = robot("panda")
    fast, _, loop = trio(chain)
    q0, Ts = smooth_path(chain, np.random.default_rng(25), 40)
    qa = qc = q0
    for T in Ts:
        a, c = fast.solve(T, qa), loop.solve(T, qc)
        assert_same(a, c)
        qa, qc = a.q, c.q


def test_iteration_budget_and_failure_equal_the_python_loop():
    """A spent iteration budget and cmax with few restarts fail the same way."""
    chain = robot("ur5")
    for extra in ({"max_iterations": 7}, {"cmax": 3, "restarts": 2}):
        fast, descent, loop = trio(chain, **extra)
        T = chain.fk(sample_q(chain, np.random.default_rng(23)))
        a, _ = solve_three((fast, descent, loop), T, chain.mid)
        assert not a.success


def test_seed_outcomes_equal_the_python_loop():
    """Invalid targets, clamped seeds, met seeds and out-of-reach targets: the compiled
    solve reports what the Python path reports; a NaN seed raises on both."""
    chain = robot("ur5")
    fast, _, loop = trio(chain)
    T_ok = chain.fk(chain.mid)
    bad = T_ok.copy()
    bad[3, 0] = 0.5
    far = T_ok.copy()
    far[:3, 3] = [10.0, 0.0, 0.0]
    huge = T_ok.copy()
    huge[:3, 3] = [1e308, 0.0, 0.0]  # rigid, but its errors overflow to inf
    outside = chain.mid.copy()
    outside[1] = chain.upper[1] + 1.0
    for T, q, extra in ((T_ok, chain.mid, None), (bad, chain.mid, None),
                        (T_ok, outside, None), (far, chain.mid, None), (huge, chain.mid, None),
                        (T_ok, chain.mid + 0.3, (chain.mid + 0.3)[None]),
                        (T_ok, chain.mid + 0.3, chain.mid[None])):
        a, c = fast.solve(T, q, extra), loop.solve(T, q, extra)
        assert_same(a, c)
    assert fast.solve(huge, chain.mid).reason.startswith("out of reach")
    nan = chain.mid.copy()
    nan[0] = np.nan
    for s in (fast, loop):
        with pytest.raises(ValueError, match="NaN"):
            s.solve(T_ok, nan)


@settings(max_examples=25, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(serial_chains(1, 7, 12), st.integers(0, 2 ** 32 - 1))
def test_random_chains_give_the_python_loops_outcome(rc, seed):
    """On random chains of 1-7 joints (continuous, prismatic, mimic joints) far targets
    from a random seed: the compiled solve gives the loop's answer."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    fast, _, loop = trio(chain, max_iterations=3000, restarts=8,
                         position_only=chain.n < 6)
    rng = np.random.default_rng(seed)
    T = chain.fk(sample_q(chain, rng))
    seed_q = sample_q(chain, rng)
    a, c = fast.solve(T, seed_q), loop.solve(T, seed_q)
    assert_same(a, c)
    assert_same_outcome(chain, fast.config, seed_q, T, a, c)


def test_it_is_used_only_where_it_applies():
    """The numpy kernels use neither (long chains use both); posture terms use the compiled
    descent's Python loop, with the loop's answer."""
    s = BlindSearchSolver(robot("ur5"), SearchConfig(kernel="numpy"))
    assert s.compiled_descent is None and s.compiled_solve is None
    s = BlindSearchSolver(snake(12), SearchConfig(kernel="numba"))
    assert s.compiled_descent is not None and s.compiled_solve is not None
    panda = robot("panda")
    fast, _, loop = trio(panda)
    for extra in ({"posture_weight": 0.2}, {"displacement_weight": 0.1}):
        s = BlindSearchSolver(panda, SearchConfig(kernel="numba", timeout=3600.0, **extra))
        assert s.compiled_solve is None
        ref = BlindSearchSolver(panda, s.config)
        ref.compiled_descent = None
        T = panda.fk(sample_q(panda, np.random.default_rng(24)))
        assert_same(s.solve(T, panda.mid), ref.solve(T, panda.mid))
