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
def test_chain_arrays_are_the_unpacked_ones(name):
    """_chain_arrays reads the same src, G, ew, T_tail, limits and settings as _unpack."""
    chain = dict(_chains())[name]
    _, fb, ib = BlindSearchSolver(chain).compiled_solve
    src, G, ew, tail, lo, hi, f = fast_solve._chain_arrays(fb, ib)
    ss = fast_solve._unpack(fb, ib)
    for got, want in ((src, ss.st.src), (G, ss.st.G), (ew, ss.st.ew), (tail, ss.st.T_tail),
                      (lo, ss.lo), (hi, ss.hi), (f, ss.f)):
        np.testing.assert_array_equal(got, want)
    assert len(f) == fast_solve.WRAP + chain.n


@pytest.mark.parametrize("position_only", [False, True])
def test_quick_return_equals_the_full_start(position_only):
    """Met, met after the clamp, just missed and far seeds: solve_start gives the code,
    answer, errors and flags of _solve_start on the unpacked buffers."""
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
            code, Q, err, used, clamped, p, o, met = fast_solve.solve_start(
                fb, ib, seed, solver._no_extra, T, 50)
            full = fast_solve._solve_start(fast_solve._unpack(fb, ib), seed, solver._no_extra,
                                           T, 50)
            assert (code, used, clamped, met) == (full[0], full[3], full[5], full[9]), (name, i)
            np.testing.assert_array_equal(Q[2], full[6])
            np.testing.assert_array_equal(Q[1], full[4])
            assert (p, o) == (full[7], full[8])
            assert (code == fast_solve.MET_BY_SEED) == (i in (0, 1, 2)), (name, i, code)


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
