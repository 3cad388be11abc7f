"""Set-up's warm-up covers every kernel signature that solving compiles.

``scripts/setup.sh`` runs ``python -m blind_search_ik.core.search.warm`` once, which
solves on two robots, so the numba cache holds what the node's first answer needs. A kernel
called later with a signature the warm-up did not compile (another dtype, a
new argument, a kernel the warm-up misses) would be compiled on the first
answer instead: 10-45 s on a fresh install (README, Performance, Start-up).
"""

import importlib.util

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig, Tracker
from blind_search_ik.core.search import warm
from core_helpers import UNTIMED, robot, smooth_path

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                reason="numba is not installed: nothing is compiled")


def dispatcher_signatures() -> dict:
    """``{module.name: set of compiled signatures}`` of every numba dispatcher in the two
    kernel modules (the kernels, and the compiled solve)."""
    from numba.core.registry import CPUDispatcher

    from blind_search_ik.core.search import fast_kernels, fast_solve

    return {f"{m.__name__}.{name}": set(obj.signatures) for m in (fast_kernels, fast_solve)
            for name, obj in vars(m).items() if isinstance(obj, CPUDispatcher)}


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
    warm.warm_up()
    before = dispatcher_signatures()
    assert any(before.values()), f"warm_up compiled nothing: {before}"
    solve_everything(name)
    after = dispatcher_signatures()
    added = {k: after[k] - before.get(k, set()) for k in after if after[k] - before.get(k, set())}
    assert not added, f"compiled after warm_up (setup.sh would not cache them): {added}"
