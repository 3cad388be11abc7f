"""Set-up's warm-up covers every kernel signature that solving compiles.

``scripts/setup.sh`` calls ``compiled_kernels("numba")`` (``fast_kernels.warm_up``)
once, so the numba cache holds what the node's first answer needs. A kernel
called later with a signature the warm-up did not compile (another dtype, a
new argument, a kernel the warm-up misses) would be compiled on the first
answer instead: 10-45 s on a fresh install (README, Performance, Start-up).
"""

import importlib.util

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig, Tracker
from blind_search_ik.core.search.backend import compiled_kernels
from core_helpers import UNTIMED, robot, smooth_path

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                reason="numba is not installed: nothing is compiled")


def dispatcher_signatures(module) -> dict:
    """``{name: set of compiled signatures}`` of every numba dispatcher in ``module``."""
    from numba.core.registry import CPUDispatcher

    return {name: set(obj.signatures) for name, obj in vars(module).items()
            if isinstance(obj, CPUDispatcher)}


def solve_everything(name: str) -> None:
    """What the node and the API do first: tracking, a far solve, a seed met, a batch."""
    chain = robot(name)
    solver = BlindSearchSolver(chain, SearchConfig(kernel="numba", timeout=UNTIMED))
    tracker = Tracker(solver)
    q, path = smooth_path(chain, np.random.default_rng(3), 5)
    for T in path:
        q = tracker.solve(T, q).q
    T_far = chain.fk(np.clip(chain.mid + 0.4, chain.lower, chain.upper))
    solver.solve(T_far, chain.mid)
    solver.solve(chain.fk(chain.mid), chain.mid)  # the seed meets the target
    solver.solve_batch(np.stack([T_far, chain.fk(chain.mid)]), chain.mid, threads=1)


@pytest.mark.parametrize("name", ["ur5", "panda", "snake12", "paper_leg", "gantry"])
def test_first_solves_compile_nothing_the_warm_up_did_not(name):
    """After warm_up, tracking, far, seed-met and batch solves add no kernel signature."""
    fast = compiled_kernels("numba")  # runs warm_up once per process
    before = dispatcher_signatures(fast)
    assert any(before.values()), f"warm_up compiled nothing: {before}"
    solve_everything(name)
    after = dispatcher_signatures(fast)
    added = {k: after[k] - before.get(k, set()) for k in after if after[k] - before.get(k, set())}
    assert not added, f"compiled after warm_up (setup.sh would not cache them): {added}"
