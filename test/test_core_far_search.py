"""Far targets: straight descents, the stop of a stalled descent, and the restarts that
fall back to increments."""

import importlib.util

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig
from blind_search_ik.core.search import far as far_module
from blind_search_ik.core.search import solver as solver_module
from core_helpers import robot, sample_q

NUMBA = importlib.util.find_spec("numba") is not None
KERNELS = ["numpy"] + (["numba"] if NUMBA else [])


def unreachable_orientations(count: int):
    """Poses of the 3-joint paper_leg whose position it reaches but not their orientation
    (its own poses turned 0.6 rad about the tip's z axis)."""
    chain, rng, a = robot("paper_leg"), np.random.default_rng(3), 0.6
    Rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    out = []
    for _ in range(count):
        T = chain.fk(sample_q(chain, rng))
        T[:3, :3] = T[:3, :3] @ Rz
        out.append(T)
    return chain, out


@pytest.mark.parametrize("kernel", KERNELS)
def test_a_descent_stuck_far_from_the_target_stops_soon(kernel):
    """A descent that reaches its (local) minimum far above the tolerances stops once its
    error has not fallen by 0.1 % over 20 iterations, instead of creeping on by
    rounding-sized steps (before: 38-52 iterations on these targets; now 24-25)."""
    chain, targets = unreachable_orientations(5)
    s = BlindSearchSolver(chain, SearchConfig(kernel=kernel, restarts=0, timeout=3600.0))
    for T in targets:
        r = s.solve(T, chain.mid)
        assert not r.success and r.position_error > 1e-3
        assert r.iterations <= solver_module._STALL_WINDOW + 10, r


def test_restarts_fall_back_to_increments_after_the_straight_ones():
    """Restarts 1-8 go straight to the target; from the 9th on every odd one approaches in
    increments of at most half the length scale and 0.8 rad."""
    schedule = [far_module.in_increments(a) for a in range(16)]
    assert schedule == [False] * 9 + [True, False, True, False, True, False, True]
    s = BlindSearchSolver(robot("ur5"), SearchConfig(kernel="numpy"))
    assert s.fallback_steps == (0.5 * s.length, 0.8)
    assert s.approach_step >= 2 * s.reach  # the default: no increments on straight attempts


@pytest.mark.skipif(not NUMBA, reason="numba is not installed")
def test_the_fallback_restarts_equal_the_python_loop():
    """With more restarts than the straight ones (targets that no attempt solves, so every
    restart runs), the compiled solve, the compiled descents and the Python loop give the
    same answer, iterations and restarts: the same attempts in increments."""
    chain, targets = unreachable_orientations(2)
    cfg = SearchConfig(kernel="numba", restarts=13, timeout=3600.0)
    fast, descent, loop = (BlindSearchSolver(chain, cfg) for _ in range(3))
    descent.compiled_solve = None
    loop.compiled_descent = None
    for T in targets:
        a, b, c = (x.solve(T, chain.mid) for x in (fast, descent, loop))
        for r in (a, b):
            np.testing.assert_array_equal(r.q, c.q)
            assert (r.iterations, r.restarts, r.success) == (c.iterations, c.restarts, False)
        assert c.restarts == 13


TWO_LINK = """<robot name="two_link">
  <link name="base"/><link name="l1"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.2" upper="2.5" effort="1" velocity="1"/></joint>
</robot>"""


def test_only_joints_whose_range_covers_a_turn_may_turn_through_a_limit():
    """A whole turn for a rotary joint of range >= 2 pi - 0.1 (here -3.14..3.14), none for a
    shorter one, nor for any joint of the Panda (ranges below a turn)."""
    from blind_search_ik import load_chain

    np.testing.assert_array_equal(far_module.wrap_turns(load_chain(TWO_LINK, "base", "tip")),
                                  [2 * np.pi, 0.0])
    assert not far_module.wrap_turns(robot("panda")).any()


@pytest.mark.parametrize("kernel", KERNELS)
def test_an_attempt_held_at_a_limit_continues_through_it(kernel):
    """The target needs j1 = 3.0 rad; from j1 = -3.0 the descent runs into the -3.14 limit
    (3.0 - 2 pi lies beyond it) and stalls there. The attempt then descends once more from
    the same angle a turn away (clamped to +3.14) and solves it without a restart (before:
    failed, held at the limit)."""
    from blind_search_ik import load_chain

    chain = load_chain(TWO_LINK, "base", "tip")
    T = chain.fk(np.array([3.0, 0.5]))
    s = BlindSearchSolver(chain, SearchConfig(kernel=kernel, restarts=0, position_only=True,
                                              timeout=3600.0))
    r = s.solve(T, np.array([-3.0, 0.5]))
    assert r.success and r.restarts == 0, r
    assert abs(r.q[0] - 3.0) < 1e-3
