"""Compile (or load from numba's cache) every kernel that solving calls, by solving.

``scripts/setup.sh`` runs ``python -m blind_search_ik.core.search.warm`` once
after installing, so the numba cache next to the installed package holds every
signature that a node's first answer needs. Without it the first answer waits
for the compiler: tens of seconds on a fresh install (README, Start-up).

The warm-up solves through the public API rather than calling kernels with
hand-made arguments: the compiled signature depends on the exact argument
types (dtype, layout, read-only or not) that the solver passes, and only the
solver knows them. ``test/test_core_warm_up.py`` checks that solving real robots
afterwards compiles nothing new.
"""

from __future__ import annotations

import numpy as np

from ..config import UNTIMED, SearchConfig
from ..robots import load_robot
from .backend import compiled_kernels
from .solver import BlindSearchSolver
from .tracker import Tracker


def warm_solves(solver: BlindSearchSolver, batch: bool = True) -> None:
    """A met seed, a short tracking path, two far targets (one beyond a waypoint segment)
    and (``batch``) a batch on one and two threads."""
    chain = solver.chain
    mid = np.asarray(chain.mid, dtype=float)
    solver.solve(chain.fk(mid), mid)
    tracker, q = Tracker(solver), mid
    for s in np.linspace(0.0, 0.02, 5):
        q = tracker.solve(chain.fk(np.clip(mid + s, chain.lower, chain.upper)), q).q
    T_far = chain.fk(np.clip(mid + 0.5, chain.lower, chain.upper))
    solver.solve(T_far, mid)
    solver.solve(chain.fk(np.clip(mid - 1.5, chain.lower, chain.upper)), mid)  # waypoints
    for threads in (1, 2) if batch else ():
        solver.solve_batch(np.stack([T_far, chain.fk(mid)]), mid, threads=threads)


def warm_goals(chain) -> None:
    """One short goal solve with every term kind that has a compiled form (the term
    kernels and the compiled goal descent), and a free-axis goal (the pose kernels)."""
    from ..goals import build_term
    solver = BlindSearchSolver(chain, SearchConfig(kernel="numba", timeout=UNTIMED,
                                                   max_iterations=2, restarts=0))
    mid = np.asarray(chain.mid, dtype=float)
    T, link = chain.fk(mid), chain.link_names[0]
    solver.solve([build_term("pose", target=T, link=link),
                  build_term("position", point=T[:3, 3], link=link, name="p"),
                  build_term("free_axis", target=T, axis=[0, 0, 1], link=link),
                  build_term("axis_bounds", target=T, link=link),
                  build_term("look_at", point=[1.0, 0, 0], axis=[0, 0, 1]),
                  build_term("plane", point=[0, 0, 0], normal=[0, 0, 1]),
                  build_term("line", point=[0, 0, 0], direction=[1, 0, 0]),
                  build_term("posture"), build_term("displacement"),
                  build_term("limit_margin")], mid)
    solver.solve(build_term("free_axis", target=T, axis=[0, 0, 1]), mid)


def warm_up(robots=("ur5", "snake12")) -> None:
    """Solve on each of ``robots`` with the numba kernels: the default settings, and
    settings whose first attempt fails (one iteration, so the compiled restarts run too).

    The defaults cover both paths: a chain of at most ``block_size`` joints (one compiled
    call per solve) and a longer one (the Python block sweep over compiled kernels).
    """
    if compiled_kernels("numba") is None:
        return  # no numba: nothing is compiled
    for robot in robots:
        chain = load_robot(robot)[0]
        for cfg in (SearchConfig(kernel="numba", timeout=UNTIMED),
                    SearchConfig(kernel="numba", timeout=UNTIMED, cmax=1, restarts=2)):
            warm_solves(BlindSearchSolver(chain, cfg))
    warm_goals(load_robot(robots[0])[0])


if __name__ == "__main__":
    warm_up()
