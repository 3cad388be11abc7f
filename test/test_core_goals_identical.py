"""Today's configurations as goals give bit-identical answers to the bare-pose solves."""

import numpy as np
import pytest

from blind_search_ik.core.goals import build_term
from blind_search_ik.core.robots import load_robot
from blind_search_ik.core.search import BlindSearchSolver
from blind_search_ik.core.urdf import load_chain
from core_helpers import HERE, sample_q, untimed

CHAINS = {name: (lambda name=name: load_robot(name)[0])
          for name in ("ur5", "panda", "gantry", "paper_leg", "snake12")}
CHAINS["random_chain_6"] = lambda: load_chain(f"{HERE}/urdf/random_chain_6.urdf", "link0",
                                              "link6")

# (SearchConfig changes of today's solve, the goal's terms for the same solve)
CONFIGS = {
    "pose": ({}, lambda T: [build_term("pose", target=T)]),
    "position_only": ({"position_only": True}, lambda T: [build_term("position", target=T)]),
    "posture_weight": ({"posture_weight": 0.01},
                       lambda T: [build_term("pose", target=T),
                                  build_term("posture", weight=0.01)]),
    "displacement_weight": ({"displacement_weight": 0.02},
                            lambda T: [build_term("pose", target=T),
                                       build_term("displacement", weight=0.02)]),
}


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
@pytest.mark.parametrize("config", list(CONFIGS))
@pytest.mark.parametrize("name", list(CHAINS))
def test_a_goal_of_todays_terms_gives_the_very_same_answer(name, config, kernel):
    chain = CHAINS[name]()
    changes, terms = CONFIGS[config]
    base = dict(kernel=kernel, max_iterations=400, restarts=2)
    today = BlindSearchSolver(chain, untimed(**dict(base, **changes)))
    ours = BlindSearchSolver(chain, untimed(**base))
    rng = np.random.default_rng(11)
    for _ in range(2):
        T, seed = chain.fk(sample_q(chain, rng)), sample_q(chain, rng)
        a, b = today.solve(T, seed), ours.solve(terms(T), seed)
        assert np.array_equal(a.q, b.q)
        assert (a.success, a.iterations, a.restarts, a.position_error, a.orientation_error) == \
            (b.success, b.iterations, b.restarts, b.position_error, b.orientation_error)
        assert b.term_errors is not None and a.term_errors is None
