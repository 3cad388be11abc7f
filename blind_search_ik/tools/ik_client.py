"""``blind-search-ik ik``: ask a running node's ``compute_ik`` service for one pose, or a
goal built from the pose by ``solve``'s goal options (sent as GoalTerm terms).

The node answers without moving anything. Exit status: 0 when the answer is
SUCCESS, 1 for any other error code (the code and message on stderr, no joints on
stdout), 2 for bad input,
or when no service answers within ``--wait`` seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

PROG = "blind-search-ik ik"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Ask a running blind_search_ik node's "
                                "compute_ik service for the joints of one pose (nothing moves).")
    p.add_argument("--xyz", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="target position in --frame [m]")
    rot = p.add_mutually_exclusive_group(required=True)
    rot.add_argument("--rpy", nargs=3, type=float, metavar=("R", "P", "Y"),
                     help="target orientation roll pitch yaw [rad]")
    rot.add_argument("--quat", nargs=4, type=float, metavar=("X", "Y", "Z", "W"),
                     help="target orientation quaternion (ROS order x y z w)")
    p.add_argument("--frame", default="", help="frame of the target (default: the chain's "
                   "base); another link of the URDF is resolved at the node's current joints")
    p.add_argument("--seed", nargs="+", metavar="NAME=VALUE",
                   help="start joints by name, covering every chain joint [rad or m] "
                   "(default: the node's current joints)")
    p.add_argument("--timeout", type=float, default=0.0,
                   help="time budget of the solve [s] (default 0: the node's own)")
    p.add_argument("--avoid-collisions", action=argparse.BooleanOptionalAction, default=True,
                   help="with the node's collision checking on, an answer that keeps "
                   "collision_margin, else GOAL_IN_COLLISION (default); --no-avoid-collisions: "
                   "collision-blind")
    p.add_argument("--service", default="/blind_search_ik/compute_ik",
                   help="service name (default: /blind_search_ik/compute_ik, the node's "
                   "private ~/compute_ik; e.g. /arm/blind_search_ik/compute_ik for a node in "
                   "namespace /arm)")
    p.add_argument("--wait", type=float, default=10.0,
                   help="how long to wait for the service to appear [s] (default 10); the "
                   "answer may take the solve's time budget on top (--timeout, or 60 s for "
                   "the node's own)")
    p.add_argument("--domain-id", type=int, help="ROS domain id (default: ROS_DOMAIN_ID)")
    p.add_argument("--json", action="store_true", help="print the answer as JSON")
    p.add_argument("--position-only", action="store_true",
                   help="only the position of the target (a position term)")
    from .cli_goals import add_goal_options
    add_goal_options(p)  # the target's point, vectors and planes: in --frame
    return p


def parse_seed(items) -> tuple:
    """``(names, positions)`` of ``NAME=VALUE`` items.

    Raises:
        ValueError: for an item without ``=`` or with a value that is not a number.
    """
    names, positions = [], []
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ValueError(f"--seed items look like NAME=VALUE, got {item!r}")
        try:
            positions.append(float(value))
        except ValueError:
            raise ValueError(f"--seed {name}: {value!r} is not a number") from None
        names.append(name)
    return names, positions


def _finite(v):
    return v if math.isfinite(v) else None


def answer_dict(response) -> dict:
    """A ComputeIK response as plain values (NaN errors as None)."""
    from ..app.outcomes import CODE_NAMES

    return {"error_code": int(response.error_code),
            "error_name": CODE_NAMES.get(int(response.error_code), str(response.error_code)),
            "message": response.message, "joint_names": list(response.solution.name),
            "positions": [float(v) for v in response.solution.position],
            "position_error": _finite(response.position_error),
            "orientation_error": _finite(response.orientation_error),
            "iterations": int(response.iterations), "solve_time": response.solve_time,
            "term_errors": {name: _finite(float(e)) for name, e in
                            zip(response.term_names, response.term_errors)}}


def _errors_text(answer: dict) -> str:
    if answer["position_error"] is None:
        return "position error n/a"
    return (f"position error {answer['position_error']:.3g} m, orientation error "
            f"{answer['orientation_error']:.3g} rad")


def failed_answer(answer: dict) -> dict:
    """A failed answer as printed: no joints (a script must not take them for a solution),
    and for INVALID_ROBOT_STATE no errors either (they would be the unsolved pose's)."""
    out = dict(answer, joint_names=[], positions=[])
    if answer["error_name"] == "INVALID_ROBOT_STATE":
        out.update(position_error=None, orientation_error=None)
    return out


def _print(answer: dict, as_json: bool) -> None:
    """SUCCESS: the joints (one ``name: value`` line each) and a ``#`` summary on stdout.
    Any other code: nothing on stdout but ``--json``'s object (without joints), the code,
    message and (if any) the best errors on stderr."""
    ok = answer["error_code"] == 1
    shown = answer if ok else failed_answer(answer)
    if as_json:
        print(json.dumps(shown))
    elif ok:
        for name, value in zip(answer["joint_names"], answer["positions"]):
            print(f"{name}: {value:.9f}")
        print(f"# {answer['error_name']}: {answer['message']}; {_errors_text(answer)}, "
              f"{answer['iterations']} iterations, {answer['solve_time'] * 1e3:.1f} ms")
    if not ok:
        best = ("" if shown["position_error"] is None else
                f" (the best joints found: {_errors_text(shown)}, no solution)")
        print(f"{PROG}: {answer['error_name']}: {answer['message']}{best}", file=sys.stderr)


def _request(args, srv_type):
    from ..core import kinematics as kin

    if not all(math.isfinite(v) for v in args.xyz + (args.rpy or args.quat)):
        raise ValueError("the target contains NaN or inf")
    if not (math.isfinite(args.timeout) and args.timeout >= 0.0):
        raise ValueError(f"--timeout must be >= 0 s, got {args.timeout}")
    if not (math.isfinite(args.wait) and args.wait > 0.0):
        raise ValueError(f"--wait must be > 0 s, got {args.wait}")
    quat = args.quat if args.quat is not None else kin.matrix_to_quat_xyzw(
        kin.rpy_to_matrix(args.rpy))
    names, positions = parse_seed(args.seed)
    req = srv_type.Request()
    req.target.header.frame_id = args.frame
    p, o = req.target.pose.position, req.target.pose.orientation
    p.x, p.y, p.z = (float(v) for v in args.xyz)
    o.x, o.y, o.z, o.w = (float(v) for v in quat)
    req.seed.name, req.seed.position = names, positions
    req.timeout = float(args.timeout)
    if hasattr(req, "avoid_collisions"):
        req.avoid_collisions = bool(args.avoid_collisions)
    elif not args.avoid_collisions:
        raise ValueError("--no-avoid-collisions: the installed blind_search_ik_interfaces has "
                         "no avoid_collisions field; rebuild it (scripts/setup.sh)")
    from .cli_goals import asks_for_goal, goal_terms, term_messages
    if asks_for_goal(args) or args.position_only:  # else the pose target, checked by the node
        from blind_search_ik_interfaces.msg import GoalTerm

        from ..core.goals import build_term
        T = kin.make_transform(kin.quat_xyzw_to_matrix(quat), args.xyz)
        terms = goal_terms(args, T, None) or [build_term("position", point=T[:3, 3])]
        req.terms = term_messages(terms, GoalTerm, args.frame)  # goal_terms names bad fields
    return req


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik ik``; returns the exit status."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0) and 2
    from ..ros.service import load_interfaces

    _, srv_type = load_interfaces()
    if isinstance(srv_type, str):
        print(f"{PROG}: the interface package does not import ({srv_type}); build it with "
              f"scripts/setup.sh", file=sys.stderr)
        return 2
    try:
        request = _request(args, srv_type)
    except ValueError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from ..ros.spinning import spin_until_done

    rclpy.init(domain_id=args.domain_id)
    node = rclpy.create_node(f"blind_search_ik_ik_{os.getpid()}")
    try:
        name = node.resolve_service_name(args.service)
        client = node.create_client(srv_type, name)
        if not client.wait_for_service(timeout_sec=args.wait):
            print(f"{PROG}: no service {name} within {args.wait:g} s", file=sys.stderr)
            return 2
        future = client.call_async(request)
        # the answer takes the solve's budget: --timeout, or the node's own (unknown
        # here; 60 s is allowed for it)
        budget = args.wait + (args.timeout if args.timeout > 0 else 60.0)
        if not spin_until_done(node, future, budget):
            print(f"{PROG}: {name} did not answer within {budget:g} s", file=sys.stderr)
            return 2
        answer = answer_dict(future.result())
    except (KeyboardInterrupt, ExternalShutdownException):
        return 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    _print(answer, args.json)
    return 0 if answer["error_code"] == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
