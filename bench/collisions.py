"""Collision-aware IK on example-robot-data arms: ours against TRAC-IK and MoveIt's fix.

Usage (the bench venv: pytracik and example-robot-data; see bench/README.md)::

    .venv-bench/bin/python bench/collisions.py                 # 50 targets per arm and scene
    .venv-bench/bin/python bench/collisions.py --targets 100 --plot docs/collisions.png

Arms and scenes: ``bench/collision_cases.py`` (Panda and UR5 with their STL collision
meshes and SRDF pairs; the arm alone, and a table with two boxes). Targets are tip poses
of random configurations the exact check (coal) finds at least ``collision_margin``
clear; every solver gets the same random seed per target, the four in rotating order from
target to target (as ``bench/run.py``: none always runs first, on the caches the others
left). Rows per arm and scene:

* ``tracik``: TRAC-IK alone (Speed, our time budget): success, share of answers in
  collision (exact check), time per solve;
* ``tracik_retry``: MoveIt's fix, TRAC-IK from new random seeds until the exact check
  passes (at most 20 solves): success, time (the exact checks included);
* ``ours_on``: our solver with the ``clearance`` term (the compiled goal search, as the
  node runs it): success, share in collision, time;
* ``ours_off``: our collision-blind pose solve (the compiled pose kernels): the same.

Also the proxy clearance per configuration (numba, after FK) against the time of one
iteration of the collision-blind search, on the 7-joint arm.

Pass marks (exit 1 when one misses): ``ours_on`` has no answer in collision, succeeds on
at least 99 % of the targets, and its median time is at most 2x ``ours_off``'s on the
same targets in the same run. The process is pinned to one core (``--cpu``).
"""

from __future__ import annotations

import os
import sys

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import socket  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path[:0] = [ROOT, HERE]

import collision_cases as cc  # noqa: E402
import peers as peerlib  # noqa: E402
from collision_runs import run_scene, proxy_cost  # noqa: E402
from pinning import pin_cpu  # noqa: E402

MARGIN = 0.01  # the node's default collision_margin [m]
RATIO_MARK, SUCCESS_MARK = 2.0, 0.99


def header(args, cpu) -> str:
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    return (f"bench/collisions.py at {commit} on {socket.gethostname()} "
            f"({platform.processor() or 'cpu'}, {os.cpu_count()} CPUs, pinned to "
            f"{'none' if cpu is None else f'cpu {cpu}'}, load {os.getloadavg()[0]:.2f}) at "
            f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; "
            f"{args.targets} targets per arm and scene, margin {MARGIN} m, seed {args.seed}")


def verdict(rows) -> list:
    """The missed pass marks, one line each."""
    out = []
    for (arm, scene), r in rows.items():
        on, off = r["ours_on"], r["ours_off"]
        if on["in_collision"] > 0:
            out.append(f"{arm}/{scene}: ours_on has {on['in_collision']:.1%} in collision")
        if on["success"] < SUCCESS_MARK:
            out.append(f"{arm}/{scene}: ours_on success {on['success']:.1%} < 99 %")
        ratio = on["median_ms"] / off["median_ms"]
        if ratio > RATIO_MARK:
            out.append(f"{arm}/{scene}: ours_on median {ratio:.1f}x ours_off (mark 2x)")
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--targets", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--arms", default=",".join(cc.ARMS))
    parser.add_argument("--scenes", default=",".join(cc.SCENES))
    parser.add_argument("--cpu", type=int, default=None, help="core to pin to (-1: none)")
    parser.add_argument("--json", default=None, help="write every row here")
    parser.add_argument("--plot", default=None, help="write the PNG plot here")
    args = parser.parse_args(argv)
    cpu = pin_cpu(args.cpu)
    print(header(args, cpu), flush=True)
    arms, notes = cc.load_arms(args.arms.split(","))
    for note in notes:
        print(f"  note: {note}")
    if not arms:
        print("FAIL: no arm loaded")
        return 2
    peerlib.TracIK.timeout = 2.0  # our SearchConfig().timeout
    rows = {}
    for arm in arms:
        for scene in args.scenes.split(","):
            rows[(arm.name, scene)] = run_scene(arm, scene, MARGIN, args.targets, args.seed)
    seven = next((a for a in arms if a.case.chain.n == 7), arms[0])
    cost = proxy_cost(seven, MARGIN, args.seed)
    print(f"proxy clearance on {seven.name} ({seven.case.chain.n} joints, "
          f"{cost['pairs']} pairs, {cost['spheres']} spheres, table scene): "
          f"{cost['proxy_us']:.2f} us per configuration (numba, after FK, {cost['batch']} "
          f"random configurations), the term's form (nothing beyond the margin) "
          f"{cost['term_us']:.2f} us; one collision-blind iteration "
          f"{cost['iteration_us']:.1f} us (median over {cost['solves']} solves): "
          f"{cost['fraction']:.1%} and {cost['term_fraction']:.1%} of it")
    print(f"load at the end {os.getloadavg()[0]:.2f}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"header": header(args, cpu), "cost": cost,
                       "rows": {f"{a}/{s}": r for (a, s), r in rows.items()}}, f, indent=1)
    if args.plot:
        from collision_plot import plot
        plot(rows, args.plot)
        print(f"plot: {args.plot}")
    missed = verdict(rows)
    print("PASS" if not missed else "FAIL: " + "; ".join(missed))
    return 0 if not missed else 1


if __name__ == "__main__":
    sys.exit(main())
