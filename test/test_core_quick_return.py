"""A seed that already meets the target is returned at once, exactly as the search returns it."""

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig, Tracker
from core_helpers import robot, sample_q

FIELDS = ("success", "position_error", "orientation_error", "iterations", "reason", "restarts",
          "seed_clamped")


def _slow(solver):
    """The same solver with the quick return turned off (its check says "not rigid", so
    the full path runs and checks the target itself)."""
    quick = solver.backend.seed_check

    def never_quick(q_in, T):
        q, finite, clamped, _, _, _ = quick(q_in, T)
        return q, finite, clamped, False, np.nan, np.nan

    solver.backend.seed_check = never_quick
    return solver


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
@pytest.mark.parametrize("extra", [{}, {"position_only": True},
                                   {"posture_weight": 0.2, "displacement_weight": 0.1}])
def test_quick_return_equals_the_full_search(kernel, extra):
    chain = robot("panda")
    cfg = SearchConfig(kernel=kernel, timeout=3600.0, **extra)
    fast, slow = BlindSearchSolver(chain, cfg), _slow(BlindSearchSolver(chain, cfg))
    rng = np.random.default_rng(8)
    for i in range(6):
        q = sample_q(chain, rng)
        T = chain.fk(q)
        seed = q + (1e-7 if i % 2 else 0.0)  # met by the seed (position error ~1e-7 m)
        if i == 4:
            seed = seed + np.where(np.arange(chain.n) == 0, 10.0, 0.0)  # clamped, not met
        a, b = fast.solve(T, seed), slow.solve(T, seed)
        np.testing.assert_array_equal(a.q, b.q)
        assert [getattr(a, f) for f in FIELDS] == [getattr(b, f) for f in FIELDS]
        if i == 4:  # the clamped seed does not meet the target: the search ran from it
            assert a.seed_clamped and a.iterations > 0
        else:  # met by the seed: returned at once
            assert a.iterations == 0 and not a.seed_clamped
        assert not a.q.flags.writeable
    assert a.success


def test_quick_return_reports_a_clamped_seed_and_keeps_it():
    chain = robot("ur5")
    solver = BlindSearchSolver(chain, SearchConfig())
    q = chain.mid.copy()
    q[0] = chain.upper[0]
    r = solver.solve(chain.fk(q), np.where(np.arange(chain.n) == 0, q + 1.0, q))
    assert r.success and r.iterations == 0 and r.seed_clamped and r.reason == "converged"
    np.testing.assert_array_equal(r.q, q)


def test_tracker_returns_the_last_answer_when_it_meets_the_next_target():
    """Along a path that pauses, the tracker's extrapolation is not taken: no joint moves."""
    chain = robot("ur5")
    tracker = Tracker(BlindSearchSolver(chain, SearchConfig()))
    q = chain.mid + 0.1
    r1 = tracker.solve(chain.fk(q), q)
    r2 = tracker.solve(chain.fk(q + 1e-3))
    r3 = tracker.solve(chain.fk(q + 1e-3))  # the same target again: the move would overshoot
    assert r1.success and r2.success and r3.success
    assert r3.iterations == 0
    np.testing.assert_array_equal(r3.q, r2.q)


def test_nan_seed_and_wrong_seed_shape_still_raise():
    solver = BlindSearchSolver(robot("ur5"), SearchConfig())
    with pytest.raises(ValueError, match="q_seed contains NaN or inf"):
        solver.solve(np.eye(4), np.full(6, np.nan))
    with pytest.raises(ValueError, match=r"q_seed: expected shape \(6,\)"):
        solver.solve(np.eye(4), np.zeros(5))
