"""Command messages: one :class:`~blind_search_ik.app.commands.Command` as the chosen type.

* ``joint_state``: sensor_msgs/JointState (names, positions, node-clock stamp);
* ``trajectory``: trajectory_msgs/JointTrajectory, header stamp zero ("start
  now"), every joint of ``command_joints`` and the points (positions,
  velocities, strictly increasing ``time_from_start``, the last at rest), as
  joint_trajectory_controller takes it with Jazzy's defaults;
* ``multi_array``: std_msgs/Float64MultiArray, positions in
  ``command_joints`` order, as forward_position_controller takes it.
"""

from __future__ import annotations

from builtin_interfaces.msg import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..app.commands import Command

MESSAGE_TYPES = {"joint_state": JointState, "trajectory": JointTrajectory,
                 "multi_array": Float64MultiArray}


def duration(seconds: float) -> Duration:
    """builtin_interfaces/Duration of ``seconds`` [s] (>= 0)."""
    ns = int(round(seconds * 1e9))
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def command_message(kind: str, command: Command, stamp):
    """The message of ``command`` for ``command_out_type`` ``kind``.

    Args:
        kind: ``"joint_state"``, ``"trajectory"`` or ``"multi_array"``.
        command: positions (and for trajectories velocities and time) in output order.
        stamp: builtin_interfaces/Time for a JointState's header.
    """
    if kind == "trajectory":
        positions = []
    else:
        positions = [float(v) for v in command.positions]
    if kind == "joint_state":
        msg = JointState(name=list(command.names), position=positions)
        msg.header.stamp = stamp
        return msg
    if kind == "trajectory":
        points = [JointTrajectoryPoint(positions=[float(x) for x in p],
                                       velocities=[float(x) for x in v],
                                       time_from_start=duration(t))
                  for p, v, t in zip(command.positions, command.velocities, command.times)]
        return JointTrajectory(joint_names=list(command.names), points=points)
    if kind == "multi_array":
        return Float64MultiArray(data=positions)
    raise ValueError(f"unknown command_out_type {kind!r}")


__all__ = ["MESSAGE_TYPES", "duration", "command_message"]
