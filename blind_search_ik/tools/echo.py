"""``blind-search-ik echo TOPIC``: print a topic's messages (``ros2 topic echo`` without ros2cli).

The message type is looked up with ``get_topic_names_and_types`` (or given with
``--type pkg/msg/Name``) and imported with importlib; the QoS follows the
publishers (TRANSIENT_LOCAL if one of them latches, best effort if one of them
is best effort). Exit status: 0 when the messages asked for arrived (or at
least one, without ``--once`` / ``--count``), 1 on timeout, 2 for bad input.
"""

from __future__ import annotations

import argparse
import array
import importlib
import os
import sys
import time


def message_class(type_name: str):
    """Import a message class from ``'pkg/msg/Name'`` (or ``'pkg/Name'``).

    Raises:
        ValueError: for a malformed name or a class that cannot be imported.
    """
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"message type must look like pkg/msg/Name, got {type_name!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"cannot import message type {type_name!r}: {exc}") from None


def to_plain(value):
    """A message as nested dicts / lists / scalars, fields in declaration order."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: to_plain(getattr(value, name))
                for name in value.get_fields_and_field_types()}
    if isinstance(value, (list, tuple, array.array)) or type(value).__name__ == "ndarray":
        return [to_plain(v) for v in value]
    if isinstance(value, bytes):
        return list(value) if len(value) != 1 else value[0]
    return value


def to_yaml(value, indent: int = 0) -> list:
    """Lines of a YAML-like rendering of :func:`to_plain` output (like ``ros2 topic echo``)."""
    pad = "  " * indent
    lines = []
    for key, v in value.items():
        if isinstance(v, dict):
            lines.append(f"{pad}{key}:")
            lines += to_yaml(v, indent + 1)
        elif isinstance(v, list):
            lines.append(f"{pad}{key}:" + (" []" if not v else ""))
            for item in v:
                if isinstance(item, dict):
                    sub = to_yaml(item, indent + 1)
                    lines.append(f"{pad}- {sub[0].strip()}")
                    lines += sub[1:]
                else:
                    lines.append(f"{pad}- {_scalar(item)}")
        else:
            lines.append(f"{pad}{key}: {_scalar(v)}")
    return lines


def _scalar(v) -> str:
    if isinstance(v, str):
        return repr(v) if v == "" or v.strip() != v or ":" in v or "\n" in v else v
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="blind-search-ik echo", description="Print the messages of "
                                "a topic (ros2 topic echo without ros2cli).")
    p.add_argument("topic", help="topic name, e.g. joint_setpoints (relative names resolve "
                   "in the root namespace)")
    p.add_argument("--type", help="message type pkg/msg/Name (default: looked up)")
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("--count", type=int, help="print N messages and exit")
    p.add_argument("--timeout", type=float, help="give up after this many seconds [s]")
    p.add_argument("--domain-id", type=int, help="ROS domain id (default: ROS_DOMAIN_ID)")
    return p


def _qos(node, topic: str):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    infos = node.get_publishers_info_by_topic(topic)
    latched = any(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
    return QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                      else ReliabilityPolicy.RELIABLE)


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik echo``; returns the exit status."""
    args = _parser().parse_args(argv)
    wanted = 1 if args.once else args.count
    if wanted is not None and wanted < 1:
        print("echo: --count must be at least 1", file=sys.stderr)
        return 2
    try:
        cls = message_class(args.type) if args.type else None
    except ValueError as exc:
        print(f"echo: {exc}", file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from ..ros.spinning import close

    rclpy.init(domain_id=args.domain_id)
    node = rclpy.create_node(f"blind_search_ik_echo_{os.getpid()}")
    deadline = None if args.timeout is None else time.monotonic() + args.timeout
    received = []
    try:
        topic = node.resolve_topic_name(args.topic)
        while cls is None or not node.get_publishers_info_by_topic(topic):
            if cls is None:
                types = dict(node.get_topic_names_and_types()).get(topic)
                cls = message_class(types[0]) if types else None
            if deadline is not None and time.monotonic() > deadline:
                print(f"echo: no publisher of {topic} within {args.timeout} s", file=sys.stderr)
                return 1
            rclpy.spin_once(node, timeout_sec=0.1)

        def show(msg):
            received.append(msg)
            if wanted is None or len(received) <= wanted:
                print("\n".join(to_yaml(to_plain(msg))) + "\n---", flush=True)

        node.create_subscription(cls, topic, show, _qos(node, topic))
        while wanted is None or len(received) < wanted:
            if deadline is not None and time.monotonic() > deadline:
                break
            rclpy.spin_once(node, timeout_sec=0.1)
    except ValueError as exc:
        print(f"echo: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        close([node])
    if wanted is not None and len(received) < wanted:
        print(f"echo: got {len(received)} of {wanted} messages on {topic}", file=sys.stderr)
        return 1
    return 0 if received else 1


if __name__ == "__main__":
    sys.exit(main())
