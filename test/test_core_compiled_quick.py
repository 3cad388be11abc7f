"""The compiled solve's quick return (a seed that meets the target, answered before the
rest of the solver's buffers are unpacked) says exactly what the full start says."""

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig, load_chain
from blind_search_ik.core.result import CONVERGED, SearchResult
from core_helpers import MIMIC_ARM, robot, sample_q

fast_solve = pytest.importorskip("blind_search_ik.core.search.fast_solve")


def _chains():
    yield "ur5", robot("ur5")
    yield "snake12", robot("snake12")  # longer than block_size: block sweeps in the buffers
    yield "paper_leg", robot("paper_leg")
    yield "mimic", load_chain(MIMIC_ARM, "base", "tip")


@pytest.mark.parametrize("name", ["ur5", "snake12", "paper_leg", "mimic"])
def test_unpack_reads_what_pack_wrote(name):
    """pack(_unpack(buffers)) gives the buffers back, bit for bit: every array is read at
    the offset and with the size it was written (a swapped or shifted read changes them)."""
    chain = dict(_chains())[name]
    _, fb, ib = BlindSearchSolver(chain).compiled_solve
    fb2, ib2 = fast_solve.pack(fast_solve._unpack(fb, ib))
    np.testing.assert_array_equal(fb2, fb)
    np.testing.assert_array_equal(ib2, ib)
    src, G, ew, tail, lo, hi, f, _, _ = fast_solve._chain_arrays(fb, ib)
    assert len(f) == fast_solve.WRAP + chain.n
    np.testing.assert_array_equal(lo, chain.lower)
    np.testing.assert_array_equal(hi, chain.upper)


@pytest.mark.parametrize("name", ["ur5", "snake12", "paper_leg", "mimic"])
def test_tip_errors_round_like_the_batched_fk(name):
    """tip_errors (the product in registers) gives pose_errors(fk_batch(q)) exactly, on
    random joints and targets."""
    from blind_search_ik.core.search.fast_kernels import fk_batch, pose_errors, tip_errors
    chain = dict(_chains())[name]
    ss = fast_solve._unpack(*BlindSearchSolver(chain).compiled_solve[1:])
    st, rng = ss.st, np.random.default_rng(11)
    for q in sample_q(chain, rng, 50):
        T = chain.fk(sample_q(chain, rng))
        want = pose_errors(fk_batch(st.G, st.ew, st.src, st.T_tail, q[None])[0], T)
        assert tip_errors(st.G, st.ew, st.src, st.T_tail, q, T) == want


@pytest.mark.parametrize("position_only", [False, True])
def test_quick_return_equals_the_full_start(position_only):
    """Met, met after the clamp, just missed and far seeds: check_seed, then solve_start
    when the seed does not meet the target, give the code, answer, errors and flags of
    _solve_start on the unpacked buffers."""
    for name, chain in _chains():
        solver = BlindSearchSolver(chain, SearchConfig(position_only=position_only))
        _, fb, ib = solver.compiled_solve
        rng = np.random.default_rng(3)
        for i, q in enumerate(sample_q(chain, rng, 8)):
            T = chain.fk(q)
            seed = q + [0.0, 1e-9, 0.0, 1e-3, 0.5, 2e-3, 0.2, 0.05][i]
            if i == 2:
                seed = np.where(np.arange(chain.n) == 0, chain.upper[0] + 1.0, q)
                T = chain.fk(chain.clamp(seed))  # met only once clamped
            q0 = np.full(chain.n, np.nan)
            code, clamped, p, o = fast_solve.check_seed(fb, ib, seed, T, q0)
            used, met, q_out = 0, code == fast_solve.MET_BY_SEED, q0
            if code == fast_solve.NOT_MET:
                code, Q, _, used, p, o, met = fast_solve.solve_start(
                    fb, ib, q0, solver._no_extra, T, 50)
                q_out = Q[1]
            full = fast_solve._solve_start(fast_solve._unpack(fb, ib), seed, solver._no_extra,
                                           T, 50)
            assert (code, used, clamped, met) == (full[0], full[3], full[5], full[9]), (name, i)
            np.testing.assert_array_equal(q_out, full[6])
            np.testing.assert_array_equal(q0, full[4])
            assert (p, o) == (full[7], full[8])
            assert (code == fast_solve.MET_BY_SEED) == (i in (0, 1, 2)), (name, i, code)
            assert clamped == bool(np.any(chain.clamp(seed) != seed)), (name, i)


def test_check_seed_codes_a_bad_seed_and_a_bad_target():
    """A NaN seed is BAD_SEED and a sheared target BAD_TARGET, with NaN errors; the solve
    then raises on the seed, and answers the target with the invalid-target reason."""
    chain = robot("ur5")
    solver = BlindSearchSolver(chain)
    _, fb, ib = solver.compiled_solve
    q = chain.mid
    bad_seed = q.copy()
    bad_seed[3] = np.nan
    sheared = chain.fk(q)
    sheared[0, 1] += 0.1
    for seed, T, want in ((bad_seed, chain.fk(q), fast_solve.BAD_SEED),
                          (q, sheared, fast_solve.BAD_TARGET)):
        code, _, p, o = fast_solve.check_seed(fb, ib, seed, T, np.empty(chain.n))
        assert code == want and np.isnan(p) and np.isnan(o)
    with pytest.raises(ValueError, match="NaN or inf"):
        solver.solve(chain.fk(q), bad_seed)
    r = solver.solve(sheared, q)
    assert not r.success and r.reason.startswith("invalid target")
    np.testing.assert_array_equal(r.q, q)


def test_result_of_equals_the_dataclass_constructor():
    """SearchResult.of builds the result SearchResult(...) builds, frozen as well."""
    q = np.arange(3.0)
    a = SearchResult.of(q, True, 1e-6, 2e-6, 3, CONVERGED, 0.5, 1, True)
    b = SearchResult(q, True, 1e-6, 2e-6, 3, CONVERGED, 0.5, 1, True)
    assert repr(a) == repr(b) and a.q is b.q
    assert [getattr(a, f) for f in b.__dataclass_fields__] == \
        [getattr(b, f) for f in b.__dataclass_fields__]
    with pytest.raises(AttributeError):
        a.success = False
