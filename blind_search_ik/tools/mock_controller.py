"""``blind-search-ik mock-controller``: a stock Jazzy controller's rules on perfect hardware.

Runs :class:`..ros.mock_controller.MockControllerNode` until Ctrl-C: it takes
commands where joint_trajectory_controller (``--type trajectory``),
forward_position_controller (``multi_array``) or a joint_state-driven sim
(``joint_state``) would, rejects what that controller rejects (logged with its
own wording, and published on ``~/rejections``), and publishes ``joint_states``.
The joints and start positions come from ``--robot`` / ``--urdf`` (the chain's
joint names and mid-limits) unless ``--joints`` / ``--initial-positions`` give
them. Exit status: 0 on Ctrl-C, 2 for bad input.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="blind-search-ik mock-controller", description="A stock "
                                "Jazzy controller's acceptance rules and motion on perfect "
                                "hardware; publishes joint_states until Ctrl-C.")
    p.add_argument("--type", choices=("trajectory", "multi_array", "joint_state"),
                   default="trajectory", help="which controller to mimic (default trajectory)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--robot", help="bundled robot name (joint names and mid-limits)")
    src.add_argument("--urdf", help="URDF file (with --base and --tip)")
    p.add_argument("--base", help="base link (default: the bundled robot's)")
    p.add_argument("--tip", help="tip link (default: the bundled robot's)")
    p.add_argument("--joints", nargs="+", metavar="NAME", help="the controller's joints, in order")
    p.add_argument("--initial-positions", nargs="+", type=float, metavar="Q",
                   help="start positions [rad or m] (default: mid-limits, or zeros)")
    p.add_argument("--rate", type=float, default=100.0,
                   help="update and joint_states rate [Hz] (default 100)")
    p.add_argument("--controller-name", default="", help="node name and topic prefix (default "
                   "joint_trajectory_controller / forward_position_controller / mock_controller)")
    p.add_argument("--allow-partial-joints-goal", action="store_true",
                   help="JTC: accept trajectories naming only some joints")
    p.add_argument("--allow-nonzero-velocity-at-trajectory-end", action="store_true",
                   help="JTC: accept a moving last point")
    p.add_argument("--no-velocity-state", action="store_true",
                   help="the hardware has no velocity state (JTC starts each message from "
                        "zero velocity)")
    p.add_argument("--namespace", default="", help="the node's namespace")
    p.add_argument("--domain-id", type=int, help="ROS domain id (default: ROS_DOMAIN_ID)")
    return p


def _load_chain(args):
    """The chain of ``--robot`` or ``--urdf`` (:func:`.cli.load_chain_of`), or None without
    either."""
    from .cli import load_chain_of

    if args.robot is None and args.urdf is None:
        return None
    return load_chain_of(args)


def controller_setup(args) -> dict:
    """``joints``, ``initial_positions`` and ``angle_wraparound`` for the node: the chain's
    (if any; mid-limits, continuous joints wrap) under the overrides, matched by name.

    Raises:
        ValueError: for no joints, or initial positions of another length.
    """
    import numpy as np

    chain = _load_chain(args)
    joints = list(args.joints or (chain.joint_names if chain is not None else ()))
    if not joints:
        raise ValueError("give --joints, --robot or --urdf")
    names = list(chain.joint_names) if chain is not None else []
    mid = {n: float(v) for n, v in zip(names, chain.mid)} if chain is not None else {}
    wraps = {} if chain is None else dict(zip(names, map(bool, ~np.isfinite(chain.lower)
                                                        & ~np.isfinite(chain.upper))))
    q0 = args.initial_positions or [mid.get(n, 0.0) for n in joints]
    if len(q0) != len(joints):
        raise ValueError(f"{len(q0)} initial positions for {len(joints)} joints {joints}")
    return {"joints": joints, "initial_positions": [float(v) for v in q0],
            "angle_wraparound": [wraps.get(n, False) for n in joints]}


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik mock-controller``; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        setup = controller_setup(args)
        if not args.rate > 0.0:
            raise ValueError(f"--rate must be > 0 Hz, got {args.rate}")
    except (ValueError, OSError) as exc:
        print(f"mock-controller: error: {exc}", file=sys.stderr)
        return 2
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    os.environ.setdefault("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(),
                                                      "blind_search_ik_logs"))
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    RCLError = _rclpy.RCLError

    from ..ros.mock_controller import MockControllerNode
    from ..ros.spinning import close

    rclpy.init(domain_id=args.domain_id)
    node = MockControllerNode(
        type=args.type, update_rate=args.rate, controller_name=args.controller_name,
        allow_partial_joints_goal=args.allow_partial_joints_goal,
        allow_nonzero_velocity_at_trajectory_end=args.allow_nonzero_velocity_at_trajectory_end,
        has_velocity_state=not args.no_velocity_state, namespace=args.namespace, **setup)
    print(f"mock-controller: {args.type} {node.get_fully_qualified_name()} on "
          f"{node.command_topic}, joints {setup['joints']}, {args.rate:g} Hz", flush=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:  # a publish of a callback on the context a signal shut down meanwhile
        if rclpy.ok():
            raise
    finally:
        close([node], executor=executor)
    return 0


if __name__ == "__main__":
    sys.exit(main())
