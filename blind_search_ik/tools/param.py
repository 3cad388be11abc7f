"""``blind-search-ik param get|set NODE NAME [VALUE]``: read or change a running node's
parameter (``ros2 param get/set`` without ros2cli), through rclpy's AsyncParameterClient.

VALUE is read as YAML, as ``ros2 param set`` reads it (``true``, ``3``, ``0.5``, ``ur5``,
``[0.0, -1.57]``), then fitted to the parameter's declared type: an integer given for a
double is taken as that double (``1`` for ``velocity_limit_scale``), an empty list as an
empty list of the declared element type, anything for a string parameter as its text.
Exit status: 0 when read or set, 1 when the node refuses the value (its reason on stderr)
or has no such parameter, 2 for bad input or when the node is not found within ``--wait``
seconds.
"""

from __future__ import annotations

import argparse
import os
import sys

PROG = "blind-search-ik param"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Read or change a parameter of a "
                                "running node (ros2 param get/set without ros2cli).")
    sub = p.add_subparsers(dest="action", required=True)
    for action, text in (("get", "print a parameter's value"),
                         ("set", "set a parameter; the node may refuse it (with a reason)")):
        a = sub.add_parser(action, help=text)
        a.add_argument("node", help="the node's name, e.g. /blind_search_ik or "
                       "/arm/blind_search_ik (a name without a leading / is taken from /)")
        a.add_argument("name", help="the parameter, e.g. velocity_limit_scale")
        if action == "set":
            a.add_argument("value", help="the new value, read as YAML: true, 3, 0.5, ur5, "
                           "[0.0, -1.57]")
        a.add_argument("--wait", type=float, default=10.0,
                       help="how long to wait for the node's parameter services [s] "
                       "(default 10)")
        a.add_argument("--domain-id", type=int, help="ROS domain id (default: ROS_DOMAIN_ID)")
    return p


def fit_value(text: str, declared: int):
    """A ParameterValue of ``text`` (YAML, as ``ros2 param set`` reads it), fitted to the
    ``declared`` ParameterType of the parameter (see the module docstring)."""
    import yaml
    from rcl_interfaces.msg import ParameterType as T, ParameterValue
    from rclpy.parameter import get_parameter_value

    ARRAYS = (T.PARAMETER_BOOL_ARRAY, T.PARAMETER_INTEGER_ARRAY, T.PARAMETER_DOUBLE_ARRAY,
              T.PARAMETER_STRING_ARRAY)

    try:
        items = yaml.safe_load(text)
        value = get_parameter_value(text)
    except yaml.YAMLError:  # not YAML (e.g. "[0, 1"): its text
        items, value = None, ParameterValue(type=T.PARAMETER_STRING, string_value=text)
    numbers = isinstance(items, list) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in items)
    if declared == T.PARAMETER_DOUBLE and value.type == T.PARAMETER_INTEGER:
        value.type, value.double_value = T.PARAMETER_DOUBLE, float(value.integer_value)
    elif declared == T.PARAMETER_STRING and value.type != T.PARAMETER_STRING:
        value.type, value.string_value = T.PARAMETER_STRING, text
    elif declared == T.PARAMETER_DOUBLE_ARRAY and numbers:  # [0, 1.5]: rclpy makes a string
        value = ParameterValue(type=declared, double_array_value=[float(v) for v in items])
    elif declared in ARRAYS and items == []:
        value = ParameterValue(type=declared)
    return value


def _ask(node, target: str, future, seconds: float):
    """The result of ``future`` (a parameter service call to ``target``); None (after saying
    so on stderr) when it does not come within ``seconds``."""
    from ..ros.spinning import spin_until_done

    if spin_until_done(node, future, seconds):
        return future.result()
    print(f"{PROG}: {target} did not answer within {seconds:g} s", file=sys.stderr)
    return None


def _get(node, client, target: str, args) -> int:
    from rclpy.parameter import parameter_value_to_python

    answer = _ask(node, target, client.get_parameters([args.name]), args.wait)
    if answer is None:
        return 2
    if not answer.values:  # rclpy answers an unset (declared) parameter with no value
        print(f"{PROG}: {target}'s parameter {args.name!r} is not set", file=sys.stderr)
        return 1
    print(parameter_value_to_python(answer.values[0]))
    return 0


def _set(node, client, target: str, args, declared: int) -> int:
    from rcl_interfaces.msg import Parameter as ParameterMsg

    value = fit_value(args.value, declared)
    answer = _ask(node, target, client.set_parameters([ParameterMsg(name=args.name,
                                                                    value=value)]), args.wait)
    if answer is None:
        return 2
    result = answer.results[0]
    if not result.successful:
        print(f"{PROG}: {target} refused {args.name}={args.value}: {result.reason}",
              file=sys.stderr)
        return 1
    print(f"set {args.name} = {args.value}")
    return 0


def _run(node, args) -> int:
    from rclpy.exceptions import NameValidationException
    from rclpy.parameter_client import AsyncParameterClient

    target = args.node if args.node.startswith("/") else "/" + args.node
    try:
        client = AsyncParameterClient(node, target)
    except NameValidationException as exc:
        print(f"{PROG}: error: {target!r} is not a node name: {exc}", file=sys.stderr)
        return 2
    if not client.wait_for_services(timeout_sec=args.wait):
        print(f"{PROG}: no node {target} within {args.wait:g} s", file=sys.stderr)
        return 2
    described = _ask(node, target, client.describe_parameters([args.name]), args.wait)
    if described is None:
        return 2
    if not described.descriptors:  # rclpy answers an undeclared name with no descriptor
        print(f"{PROG}: {target} has no parameter {args.name!r}", file=sys.stderr)
        return 1
    if args.action == "get":
        return _get(node, client, target, args)
    return _set(node, client, target, args, described.descriptors[0].type)


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik param``; returns the exit status."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0) and 2
    if not args.wait > 0.0:
        print(f"{PROG}: error: --wait must be > 0 s, got {args.wait}", file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init(domain_id=args.domain_id)
    node = rclpy.create_node(f"blind_search_ik_param_{os.getpid()}")
    try:
        return _run(node, args)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
