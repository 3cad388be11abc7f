"""Collision-aware solving: success, share of answers in collision, and time.

Usage (the project's .venv; no peers, no ROS)::

    .venv/bin/python bench/collisions.py                 # 40 targets per scene
    .venv/bin/python bench/collisions.py --targets 100 --seed 3

The robot is the 4-joint fixture with primitive collision shapes
(``test/urdf/collision/arm4_collision.urdf``). Targets are tip positions (the arm is
redundant for them: many answers, some in collision) of random
configurations that the exact check (coal) finds at least ``collision_margin`` clear,
in two scenes: the robot alone, and a table-top scene (a table and a box). Seeds are
random configurations within the limits. Rows per scene:

* ``off``: collision-blind solving (the pose kernels, position only): success, share of answers in
  collision (exact check), time per solve;
* ``retry``: MoveIt's fix, collision-blind solves from new random seeds until the exact
  check passes (at most 20): success, time;
* ``on``: the ``clearance`` term in the goal search (compiled unless ``--kernel numpy``):
  success, share in collision
  (the goal is 0), time.

Also the proxy clearance per configuration (numpy batch of 1000, numba).

Prints what it measured, where and when; exits 1 when ``on`` has an answer in collision
or its success is under 99 %.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import socket
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from blind_search_ik.core.collision.checker import CollisionChecker  # noqa: E402
from blind_search_ik.core.collision.compiled import clearance_batch  # noqa: E402
from blind_search_ik.core.collision.geometry import load_geometry  # noqa: E402
from blind_search_ik.core.collision.kernels import pack  # noqa: E402
from blind_search_ik.core.collision.scene import load_obstacles  # noqa: E402
from blind_search_ik.core.config import SearchConfig  # noqa: E402
from blind_search_ik.core.goals import Goal  # noqa: E402
from blind_search_ik.core.goals.clearance import ClearanceTerm  # noqa: E402
from blind_search_ik.core.goals.spec import build_term  # noqa: E402
from blind_search_ik.core.search.solver import BlindSearchSolver  # noqa: E402

URDF = os.path.join(ROOT, "test", "urdf", "collision", "arm4_collision.urdf")
POSITIONS = {"pan_joint": 0.5}
MARGIN = 0.02
SCENES = {"alone": {},
          "table": {"table": {"type": "box", "size": [0.5, 1.2, 0.04], "xyz": [0.55, 0, 0.3]},
                    "box": {"type": "box", "size": [0.15, 0.15, 0.15],
                            "xyz": [0.45, -0.3, 0.395]}}}
RETRIES = 20


def targets(checker, chain, count, rng):
    out = []
    while len(out) < count:
        q = rng.uniform(chain.lower, chain.upper)
        if checker.verify(q).ok:
            out.append(chain.fk(q)[:3, 3])
    return out


def row(name, ok, hit, seconds):
    n = len(ok)
    share = "" if hit is None else f"{np.mean(hit):6.1%}"
    print(f"  {name:<6} success {np.mean(ok):6.1%}  in collision {share:>6}  "
          f"time/solve median {1e3 * np.median(seconds):7.2f} ms  max {1e3 * np.max(seconds):7.2f} ms"
          f"  ({n} targets)")


def scene(name, spec, args, geometry, chain):
    checker = CollisionChecker(geometry, chain, MARGIN, load_obstacles(spec), POSITIONS)
    rng = np.random.default_rng(args.seed)
    goals = targets(checker, chain, args.targets, rng)
    seeds = rng.uniform(chain.lower, chain.upper, (args.targets, chain.n))
    blind = BlindSearchSolver(chain, SearchConfig(timeout=5.0))
    aware = BlindSearchSolver(chain, SearchConfig(kernel=args.kernel, timeout=5.0))
    blind.solve(build_term("position", point=goals[0]), seeds[0])  # warm (numba)
    term = ClearanceTerm(checker)
    print(f"scene {name}: {len(checker.proxy.link_pairs)} link pairs, "
          f"{len(checker.obstacles_all())} obstacles, {len(checker.proxy.s_radius)} spheres")
    res = {"off": ([], [], []), "retry": ([], [], []), "on": ([], [], [])}
    for T, seed in zip(goals, seeds):
        t = time.perf_counter()
        r = blind.solve(build_term("position", point=T), seed)
        res["off"][2].append(time.perf_counter() - t)
        hit = not checker.verify(r.q).ok
        res["off"][0].append(r.success)
        res["off"][1].append(hit)
        t = time.perf_counter()
        ok, s = r.success and not hit, seed
        for _ in range(RETRIES if not ok else 0):
            s = rng.uniform(chain.lower, chain.upper)
            r2 = blind.solve(build_term("position", point=T), s)
            if r2.success and checker.verify(r2.q).ok:
                ok = True
                break
        res["retry"][2].append(res["off"][2][-1] + time.perf_counter() - t)
        res["retry"][0].append(ok)
        t = time.perf_counter()
        r = aware.solve(Goal([build_term("position", point=T), term]), seed)
        res["on"][2].append(time.perf_counter() - t)
        res["on"][0].append(r.success)
        res["on"][1].append(r.success and not checker.verify(r.q).ok)
    row("off", res["off"][0], res["off"][1], res["off"][2])
    row("retry", res["retry"][0], None, res["retry"][2])
    row("on", res["on"][0], res["on"][1], res["on"][2])
    q = rng.uniform(chain.lower, chain.upper, (1000, chain.n))
    t = time.perf_counter()
    checker.clearance(q)
    numpy_us = 1e6 * (time.perf_counter() - t) / len(q)
    params = pack(checker.proxy, chain)
    T_links = chain.fk_links(q)
    clearance_batch(T_links[:2], params)
    t = time.perf_counter()
    clearance_batch(T_links, params)
    numba_us = 1e6 * (time.perf_counter() - t) / len(q)
    print(f"  proxy clearance per configuration: numpy {numpy_us:.2f} us, numba "
          f"{numba_us:.2f} us (after FK)")
    return np.mean(res["on"][0]) >= 0.99 and not any(res["on"][1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--targets", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kernel", default="auto", choices=("auto", "numpy"),
                        help="the goal search with the clearance term: compiled (auto) or numpy")
    args = parser.parse_args(argv)
    print(f"bench/collisions.py on {socket.gethostname()} ({platform.processor() or 'cpu'}, "
          f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}) at "
          f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; "
          f"{args.targets} targets per scene, margin {MARGIN} m, goal search kernel {args.kernel}")
    geometry = load_geometry(URDF)
    chain = geometry.model.chain("base_link", "tool")
    passed = [scene(name, spec, args, geometry, chain) for name, spec in SCENES.items()]
    print("PASS" if all(passed) else "FAIL: 'on' has answers in collision or under 99 %")
    return 0 if all(passed) else 1


if __name__ == "__main__":
    sys.exit(main())
