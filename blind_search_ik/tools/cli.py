"""``blind-search-ik``: solve from the shell, reach studies, and the ROS tools (ik, demo, ...).

Exit status of ``solve`` and ``batch`` (and of ``ik``, which asks a running node): 0
solved (every pose), 1 error flag raised (for some pose) or a failure code (reason on
stderr), 2 bad input (or, for ``ik``, no service in time).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .cli_goals import add_goal_options, goal_terms
from .inputs import (add_robot_options, load_chain_of, poses_to_transforms,  # noqa: F401
                     read_array as _read_array)

ROS_TOOLS = {
    "demo": ("blind_search_ik.tools.demo", "start the node on a bundled arm plus a client that "
             "streams targets and prints a summary"),
    "ik": ("blind_search_ik.tools.ik_client", "ask a running node's compute_ik service for the "
           "joints of one pose (nothing moves)"),
    "echo": ("blind_search_ik.tools.echo", "print the messages of a topic (ros2 topic echo without "
             "ros2cli)"),
    "param": ("blind_search_ik.tools.param", "read or change a running node's parameter "
              "(ros2 param get/set without ros2cli)"),
    "load": ("blind_search_ik.tools.load", "stream targets at a high rate at a node and report "
             "latency, drops and memory"),
    "reach-markers": ("blind_search_ik.tools.reach_markers", "publish a reach study's scored "
                      "points as a visualization_msgs/MarkerArray (RViz's heat map)"),
    "mock-controller": ("blind_search_ik.tools.mock_controller", "a stock Jazzy controller's "
                        "acceptance rules and motion on perfect hardware (publishes "
                        "joint_states)"),
}


def _solve_parser(sub) -> None:
    p = sub.add_parser("solve", help="solve IK for one pose and print the joints")
    add_robot_options(p)
    p.add_argument("--xyz", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="target position in the base frame [m]")
    rot = p.add_mutually_exclusive_group()
    rot.add_argument("--quat", nargs=4, type=float, metavar=("X", "Y", "Z", "W"),
                     help="target orientation quaternion (ROS order x y z w)")
    rot.add_argument("--rpy", nargs=3, type=float, metavar=("R", "P", "Y"),
                     help="target orientation roll pitch yaw [rad]")
    p.add_argument("--seed", nargs="+", type=float, help="seed joint values (default: mid-limits)")
    p.add_argument("--position-only", action="store_true", help="ignore the orientation")
    add_goal_options(p)
    p.add_argument("--json", action="store_true", help="print JSON")


def _batch_parser(sub) -> None:
    p = sub.add_parser("batch", help="solve IK for every pose of a file (in parallel) and "
                       "write the joints to an .npz")
    add_robot_options(p)
    p.add_argument("--poses", required=True,
                   help=".npy of shape (k, 4, 4) or (k, 7), or a CSV with k rows of 7 numbers "
                        "x y z qx qy qz qw (base frame, m; quaternions are normalised)")
    p.add_argument("--seeds", help=".npy or CSV: (k, n) one seed per pose or (n,) one for all "
                                   "(default: mid-limits)")
    p.add_argument("--threads", type=int, help="worker threads (default: every core)")
    p.add_argument("--position-only", action="store_true", help="ignore the orientation")
    add_goal_options(p)
    p.add_argument("--out", required=True, help="output .npz: q, success, position_error, "
                                                "orientation_error, iterations, reason, "
                                                "joint_names")


def _run_batch(args) -> int:
    from ..core.config import SearchConfig
    from ..core.search import BlindSearchSolver

    try:
        chain = load_chain_of(args)
        T = poses_to_transforms(_read_array(args.poses))
        seeds = None if args.seeds is None else _read_array(args.seeds)
        if seeds is not None and seeds.ndim == 2 and seeds.shape[0] == 1:
            seeds = seeds[0]
        solver = BlindSearchSolver(chain, SearchConfig(position_only=args.position_only))
        goals = [goal_terms(args, Ti, chain) for Ti in T] if np.all(np.isfinite(T)) else [None]
        out = solver.solve_batch(T if goals[0] is None else goals, seeds, threads=args.threads)
    except (ValueError, OSError) as exc:
        print(f"blind-search-ik: error: {exc}", file=sys.stderr)
        return 2
    np.savez(args.out, q=out.q, success=out.success, position_error=out.position_error,
             orientation_error=out.orientation_error, iterations=out.iterations,
             reason=out.reason, joint_names=np.array(chain.joint_names, dtype=str))
    solved = int(out.success.sum())
    print(f"# {solved} of {len(out)} poses solved; wrote {args.out}")
    for i in np.flatnonzero(~out.success)[:10]:
        print(f"blind-search-ik: error flag: pose {i}: {out.reason[i]}", file=sys.stderr)
    return 0 if solved == len(out) else 1


def _run_solve(args) -> int:
    from ..core import kinematics as kin
    from ..core.config import SearchConfig
    from ..core.search import BlindSearchSolver

    try:
        chain = load_chain_of(args)
        if args.quat is not None:
            R = kin.quat_xyzw_to_matrix(args.quat)
        elif args.rpy is not None:
            R = kin.rpy_to_matrix(args.rpy)
        elif args.position_only or args.look_at is not None:
            R = np.eye(3)
        else:
            raise ValueError("give --quat or --rpy, or --position-only or --look-at")
        if not np.all(np.isfinite(args.xyz)) or (args.rpy is not None and
                                                  not np.all(np.isfinite(args.rpy))):
            raise ValueError("the target contains NaN or inf")
        solver = BlindSearchSolver(chain, SearchConfig(position_only=args.position_only))
        T = kin.make_transform(R, args.xyz)
        result = solver.solve(goal_terms(args, T, chain) or T, args.seed)
    except ValueError as exc:
        print(f"blind-search-ik: error: {exc}", file=sys.stderr)
        return 2
    if result.seed_clamped:
        print(f"blind-search-ik: warning: {_clamped_text(chain, args.seed)}", file=sys.stderr)
    _print_result(chain, result, args.json)
    if not result.success:
        print(f"blind-search-ik: error flag: {result.reason}", file=sys.stderr)
        return 1
    return 0


def _clamped_text(chain, seed) -> str:
    """Which joints of ``seed: (n,)`` lie outside the chain's limits (the solve clamped them)."""
    out = [f"{name} {value:g} to [{lo:g}, {hi:g}]"
           for name, value, lo, hi in zip(chain.joint_names, seed, chain.lower, chain.upper)
           if not lo <= value <= hi]
    return "the seed is outside the joint limits and was clamped: " + ", ".join(out)


def _print_result(chain, result, as_json: bool) -> None:
    if as_json:
        print(json.dumps({
            "joint_names": list(chain.joint_names), "positions": result.q.tolist(),
            "success": result.success, "reason": result.reason,
            "position_error": result.position_error,
            "orientation_error": result.orientation_error, "iterations": result.iterations,
            "solve_time": result.solve_time, "term_errors": result.term_errors}))
        return
    for name, value in zip(chain.joint_names, result.q):
        print(f"{name}: {value:.9f}")
    print(f"# {result.reason}; position error {result.position_error:.3g} m, orientation "
          f"error {result.orientation_error:.3g} rad, {result.iterations} iterations, "
          f"{result.solve_time * 1e3:.1f} ms")
    if result.term_errors:
        print("# term errors: " + ", ".join(f"{k} {v:.3g}" for k, v in result.term_errors.items()))


def main(argv=None) -> int:
    """Entry point of the ``blind-search-ik`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ROS_TOOLS:
        import importlib

        return int(importlib.import_module(ROS_TOOLS[argv[0]][0]).main(argv[1:]) or 0)
    parser = argparse.ArgumentParser(prog="blind-search-ik", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _solve_parser(sub)
    _batch_parser(sub)
    from . import reach
    reach.add_parser(sub)
    for name, (_, help_text) in ROS_TOOLS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    args = parser.parse_args(argv)
    if args.command == "reach":
        return reach.run(args)
    return _run_batch(args) if args.command == "batch" else _run_solve(args)


if __name__ == "__main__":
    sys.exit(main())
