"""``blind-search-ik reach-markers RESULTS.npz``: publish a reach study's scored points as a
``visualization_msgs/MarkerArray`` (latched), so that RViz shows the heat map.

Two SPHERE_LIST markers in namespace ``reach``: id 0 the reached targets, each coloured by
its combined score (red 0, yellow 0.5, green 1); id 1 the unreached targets, grey. The
points are in the frame the study's targets were given in (``--frame``). Exit status: 0,
or 2 for a bad results file or option.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def score_colours(score: np.ndarray) -> np.ndarray:
    """``(k, 4)`` RGBA in ``[0, 1]``: red at 0, yellow at 0.5, green at 1 (clipped)."""
    s = np.clip(np.asarray(score, dtype=float), 0.0, 1.0)
    return np.stack([np.minimum(1.0, 2.0 - 2.0 * s), np.minimum(1.0, 2.0 * s),
                     np.zeros_like(s), np.ones_like(s)], axis=1)


def marker_array(result, frame_id: str, size: float = 0.01, stamp=None):
    """The ``MarkerArray`` of a ``ReachResult`` (see the module docstring).

    Args:
        result: the study's results; frame_id: the frame of its targets;
        size: sphere diameter [m]; stamp: a ``builtin_interfaces/Time`` (default zero).
    """
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray

    T = result.T_world_base
    P = result.points @ T[:3, :3].T + T[:3, 3]
    out = MarkerArray()
    for mid, rows, colours in ((0, result.reached, score_colours(result.score[result.reached])),
                               (1, ~result.reached, None)):
        m = Marker(ns="reach", id=mid, type=Marker.SPHERE_LIST, action=Marker.ADD)
        m.header.frame_id = frame_id
        if stamp is not None:
            m.header.stamp = stamp
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = float(size)
        m.color = ColorRGBA(r=0.6, g=0.6, b=0.6, a=1.0)
        m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in P[rows]]
        if colours is not None:
            m.colors = [ColorRGBA(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))
                        for c in colours]
        out.markers.append(m)
    return out


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="blind-search-ik reach-markers", description=__doc__
                                .split("\n")[0].split(": ", 1)[1])
    p.add_argument("results", help="results file of blind-search-ik reach (.npz)")
    p.add_argument("--frame", default="base_link", help="frame of the targets (default "
                   "base_link)")
    p.add_argument("--topic", default="reach_markers", help="topic (default reach_markers)")
    p.add_argument("--size", type=float, default=0.01, help="sphere diameter [m]")
    p.add_argument("--duration", type=float, help="exit after this many seconds [s] "
                   "(default: run until interrupted)")
    p.add_argument("--domain-id", type=int, help="ROS domain id (default: ROS_DOMAIN_ID)")
    return p


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik reach-markers``; returns the exit status."""
    from ..core.reach import ReachResult

    args = _parser().parse_args(argv)
    try:
        if not (np.isfinite(args.size) and args.size > 0):
            raise ValueError(f"--size must be a positive number [m], got {args.size}")
        result = ReachResult.load(args.results)
    except (ValueError, OSError, KeyError) as exc:
        print(f"reach-markers: error: {exc}", file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from visualization_msgs.msg import MarkerArray

    from ..ros.spinning import close

    rclpy.init(domain_id=args.domain_id)
    node = rclpy.create_node(f"blind_search_ik_reach_markers_{os.getpid()}")
    try:
        qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        pub = node.create_publisher(MarkerArray, args.topic, qos)
        pub.publish(marker_array(result, args.frame, args.size,
                                 node.get_clock().now().to_msg()))
        print(f"# published {int(result.reached.sum())} reached and "
              f"{int((~result.reached).sum())} unreached targets on "
              f"{node.resolve_topic_name(args.topic)}", flush=True)
        end = None if args.duration is None else time.monotonic() + args.duration
        while end is None or time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        close([node])
    return 0


if __name__ == "__main__":
    sys.exit(main())
