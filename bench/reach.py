"""Reach-study throughput: targets per second of a study against a plain per-target loop.

Usage (the project venv)::

    .venv/bin/python bench/reach.py [--robots ur5,panda] [--points 600] [--pass-mark 1.0]

For each robot, the shipped curved panel (``core/reach/panel.stl``) in front of it,
``--points`` targets sampled on it. Rows: a plain loop of ``solve`` from mid-limits over
the whole-pose targets (no scores), the study (chunked ``solve_batch``, seeds from
neighbouring answers, FK check and every evaluator) on 1 and 2 local workers over the
same targets, the study of the free-axis targets, and, where pytracik imports (the bench
venv, README.md), a TRAC-IK loop from mid-limits over the whole-pose targets (its answers
FK-checked with our tolerances). Prints targets per second of wall time and the share
reached. Exits 1 when the study on 1 worker is slower than
``--pass-mark`` times the loop on a robot. Noisy on a shared machine: compare within a run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.dirname(HERE), HERE]

from blind_search_ik import BlindSearchSolver, load_robot  # noqa: E402
from blind_search_ik.core import kinematics as kin  # noqa: E402
from blind_search_ik.core.reach import ReachStudy, Targets, from_mesh, study_config  # noqa
from blind_search_ik.core.reach.workpieces import PANEL  # noqa: E402

# where the panel goes in each robot's base frame [m]
PLACES = {"ur5": [0.45, 0.1, 0.15], "panda": [0.5, 0.0, 0.25]}


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def tracik_row(name, chain, pose, config) -> list:
    """``[(label, seconds, share reached)]`` of a TRAC-IK loop, or ``[]`` without pytracik."""
    try:
        import models
        import peers
        from blind_search_ik.core.robots import ROBOTS, robot_path

        spec = ROBOTS[name]
        tracik = peers.TracIK(models.make_case(name, "bundled", robot_path(name),
                                               spec.base_link, spec.tip_link))
    except Exception as exc:  # pytracik missing, or it cannot model the robot
        print(f"# TRAC-IK unavailable on {name}: {type(exc).__name__}: {exc}")
        return []
    out, t = timed(lambda: [tracik.solve(T, chain.mid, "far")[0] for T in pose.T_base_target])
    ok = []
    for T, q in zip(pose.T_base_target, out):
        if q is None:
            ok.append(False)
            continue
        tip = chain.fk(q)
        R = tip[:3, :3].T @ T[:3, :3]
        ok.append(np.linalg.norm(tip[:3, 3] - T[:3, 3]) <= config.etol and
                  np.arccos(np.clip(0.5 * (np.trace(R) - 1), -1, 1)) <= config.orientation_tolerance)
    return [(f"TRAC-IK loop from mid-limits (pose, {peers.TracIK.timeout * 1e3:.0f} ms)", t,
             np.mean(ok))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="ur5,panda")
    ap.add_argument("--points", type=int, default=600)
    ap.add_argument("--pass-mark", type=float, default=1.0,
                    help="least study (1 worker) / loop throughput ratio")
    args = ap.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, cwd=HERE).stdout.strip()
    print(f"# code {commit}, load average {os.getloadavg()}, cores {os.cpu_count()}, "
          f"{args.points} targets on the panel per robot")
    print("| robot | joints | run | targets/s | reached |")
    print("|---|---|---|---|---|")
    failed = []
    for name in args.robots.split(","):
        chain, _ = load_robot(name)
        W = kin.make_transform(xyz=PLACES.get(name, [0.45, 0.0, 0.2]))
        free = from_mesh(PANEL, args.points, W, seed=0)
        pose = Targets(free.T_base_target, "pose", free.tool_axis, free.normal)
        config = study_config()
        solver = BlindSearchSolver(chain, config)
        ReachStudy(chain, config).run(pose.take(np.arange(20)), workers=1)  # compile, warm
        [solver.solve(T, chain.mid) for T in pose.T_base_target[:20]]  # and the loop's path
        loop, t_loop = timed(lambda: [solver.solve(T, chain.mid) for T in pose.T_base_target])
        rows = [("solve loop from mid-limits (pose)", t_loop,
                 np.mean([r.success for r in loop]))]
        for workers in (1, 2):
            r, t = timed(lambda: ReachStudy(chain, config).run(pose, workers=workers))
            rows.append((f"study, {workers} worker(s) (pose)", t, r.reached.mean()))
        r, t = timed(lambda: ReachStudy(chain, config).run(free, workers=2))
        rows.append(("study, 2 workers (free axis)", t, r.reached.mean()))
        rows += tracik_row(name, chain, pose, config)
        for label, t, share in rows:
            print(f"| {name} | {chain.n} | {label} | {args.points / t:.0f} | "
                  f"{100 * share:.1f} % |", flush=True)
        ratio = t_loop / rows[1][1]
        print(f"# {name}: study (1 worker) / loop throughput {ratio:.2f} "
              f"(pass mark {args.pass_mark})")
        if ratio < args.pass_mark:
            failed.append(name)
    if failed:
        print(f"# below the pass mark: {', '.join(failed)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
