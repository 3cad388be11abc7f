"""What Jazzy's joint_trajectory_controller (JTC) accepts, as plain data, with no ROS import.

A model of ``ros2_controllers`` (branch ``jazzy``),
``joint_trajectory_controller/src/joint_trajectory_controller.cpp``:
:func:`validate_trajectory` is ``validate_trajectory_msg`` (same checks, same
order, the same ``RCLCPP_ERROR`` texts with the same number formats);
:func:`fill_partial_goal` and :func:`sort_to_local_joint_order` are the
functions of those names, which JTC applies when ``update()`` picks a message up.

Times are [s] floats here; where JTC compares ``rclcpp::Time`` / ``Duration``
(integer nanoseconds), this module compares the nanoseconds a message would carry.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

FLOAT_EPS = float(np.finfo(np.float32).eps)  # std::numeric_limits<float>::epsilon()


def as_floats(values) -> tuple:
    """Any sequence or array of numbers as a flat tuple of Python floats."""
    return tuple(float(v) for v in np.asarray(values, dtype=float).ravel())


def to_ns(seconds: float) -> int:
    """[s] -> the integer nanoseconds of a ``builtin_interfaces`` Time or Duration."""
    return int(round(float(seconds) * 1e9))


@dataclass(frozen=True)
class TrajectoryPoint:
    """One ``trajectory_msgs/JointTrajectoryPoint``, in the message's joint order.

    Attributes:
        positions: ``(k,)`` [rad or m], ``k`` = number of joint names (or ``()``).
        velocities: ``()`` or ``(k,)`` [rad/s or m/s].
        accelerations: ``()`` or ``(k,)`` [rad/s^2 or m/s^2].
        effort: ``()`` or ``(k,)`` [N m or N].
        time_from_start: [s] after the trajectory's start.
    """

    positions: tuple = ()
    velocities: tuple = ()
    accelerations: tuple = ()
    effort: tuple = ()
    time_from_start: float = 0.0

    def __post_init__(self):
        for name in ("positions", "velocities", "accelerations", "effort"):
            object.__setattr__(self, name, as_floats(getattr(self, name)))
        object.__setattr__(self, "time_from_start", float(self.time_from_start))


@dataclass(frozen=True)
class JointTrajectory:
    """One ``trajectory_msgs/JointTrajectory``.

    Attributes:
        joint_names: ``k`` names, the order of every point's fields.
        points: :class:`TrajectoryPoint` tuple.
        stamp: ``header.stamp`` [s]; 0.0 means "start now" (at the pickup).
    """

    joint_names: tuple = ()
    points: tuple = ()
    stamp: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "points", tuple(self.points))
        object.__setattr__(self, "stamp", float(self.stamp))


@dataclass(frozen=True)
class JtcRules:
    """The JTC parameters that decide acceptance; defaults are Jazzy's
    (``joint_trajectory_controller_parameters.yaml``).

    Attributes:
        joints: the controller's ``joints`` parameter, in its order.
        allow_partial_joints_goal: accept goals naming only some joints.
        allow_nonzero_velocity_at_trajectory_end: accept a moving last point.
        allow_integration_in_goal_trajectories: accept points without positions.
        has_effort_command_interface: the controller commands effort.
    """

    joints: tuple = field(default=())
    allow_partial_joints_goal: bool = False
    allow_nonzero_velocity_at_trajectory_end: bool = False
    allow_integration_in_goal_trajectories: bool = False
    has_effort_command_interface: bool = False

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))


def _field_error(count: int, values: tuple, name: str, i: int, allow_empty: bool) -> str:
    """``validate_trajectory_point_field``: "" or its error text."""
    if allow_empty and not values:
        return ""
    if count != len(values):
        return (f"Mismatch between joint_names size ({count}) and {name} ({len(values)}) "
                f"at point #{i}.")
    return ""


def _point_errors(rules: JtcRules, count: int, point: TrajectoryPoint, i: int) -> list:
    """The per-point field checks of ``validate_trajectory_msg``: the texts it logs."""
    if rules.allow_integration_in_goal_trajectories:
        if not (point.positions or point.velocities or point.accelerations):
            return ["The given trajectory has no position, velocity, or acceleration points."]
        # JTC evaluates all three (no short circuit), so each mismatch is logged
        out = [_field_error(count, getattr(point, name), name, i, False)
               for name in ("positions", "velocities", "accelerations") if getattr(point, name)]
        out = [e for e in out if e]
    else:  # || short-circuits: the first mismatch only
        out = [e for e in (_field_error(count, point.positions, "positions", i, False),
                           _field_error(count, point.velocities, "velocities", i, True),
                           _field_error(count, point.accelerations, "accelerations", i, True))
               if e][:1]
    if not out and not rules.has_effort_command_interface and point.effort:
        out = ["Trajectories with effort fields are only supported for controllers using the "
               "'effort' command interface."]
    return out


def _end_velocity_error(traj: JointTrajectory) -> str:
    """The "end at rest" check (float epsilon, ``fabs(v) > eps``)."""
    for i, v in enumerate(traj.points[-1].velocities):
        if abs(v) > FLOAT_EPS:
            if i >= len(traj.joint_names):  # joint_names.at(i) throws in JTC
                return (f"std::out_of_range: joint_names.at({i}) (JTC's callback throws on a "
                        "last point with more velocities than joint names)")
            return (f"Velocity of last trajectory point of joint {traj.joint_names[i]} is not "
                    f"zero: {v:.15f}")
    return ""


def _timing_error(traj: JointTrajectory, now: float) -> str:
    """A non-zero stamp must not end in the past (``trajectory_end_time < now()``)."""
    if traj.stamp != 0.0:
        end_ns = to_ns(traj.stamp) + to_ns(traj.points[-1].time_from_start)
        if end_ns < to_ns(now):
            return (f"Received trajectory with non-zero start time ({traj.stamp:f}) that ends "
                    f"in the past ({end_ns * 1e-9:f})")
    return ""


def validate_trajectory(rules: JtcRules, traj: JointTrajectory, now: float) -> str:
    """``JointTrajectoryController::validate_trajectory_msg``: every check, in its order.

    Args:
        rules: the controller's parameters.
        traj: the incoming message.
        now: the controller's clock [s] (``get_node()->now()``).

    Returns:
        "" if accepted, else the text JTC logs at ERROR (several lines joined by
        newlines where JTC logs several, which only the integration branch does).
    """
    names, joints = traj.joint_names, rules.joints
    if not rules.allow_partial_joints_goal and len(names) != len(joints):
        return "Joints on incoming trajectory don't match the controller joints."
    if not names:
        return "Empty joint names on incoming trajectory."
    if not traj.points:
        return "Empty trajectory received."
    for name in names:
        if name not in joints:
            return f"Incoming joint {name} doesn't match the controller's joints."
    error = "" if rules.allow_nonzero_velocity_at_trajectory_end else _end_velocity_error(traj)
    error = error or _timing_error(traj, now)
    if error:
        return error
    previous = 0
    for i, point in enumerate(traj.points):
        tfs = to_ns(point.time_from_start)
        if i > 0 and tfs <= previous:
            return (f"Time between points {i - 1} and {i} is not strictly increasing, it is "
                    f"{previous * 1e-9:f} and {tfs * 1e-9:f} respectively")
        previous = tfs
        errors = _point_errors(rules, len(names), point, i)
        if errors:
            return "\n".join(errors)
    return ""


def fill_partial_goal(traj: JointTrajectory, joints: tuple, hold) -> JointTrajectory:
    """``fill_partial_goal``: append each controller joint the message lacks, holding ``hold``.

    Args:
        traj: an accepted message.
        joints: the controller's joints, ``n`` names.
        hold: ``(n,)`` the position command now [rad or m], in ``joints`` order.

    Returns:
        The message unchanged if it names ``n`` joints; else with the missing
        names appended and, in each point, their position (if the point has
        positions) and a zero velocity / acceleration / effort where the point
        has that field.
    """
    if len(traj.joint_names) == len(joints):
        return traj
    missing = [j for j, name in enumerate(joints) if name not in traj.joint_names]
    held, zeros = tuple(float(hold[j]) for j in missing), (0.0,) * len(missing)

    def pad(values: tuple, tail: tuple) -> tuple:  # only fields the point has
        return values + tail if values else values

    points = tuple(replace(p, positions=pad(p.positions, held), velocities=pad(p.velocities, zeros),
                           accelerations=pad(p.accelerations, zeros), effort=pad(p.effort, zeros))
                   for p in traj.points)
    return replace(traj, joint_names=traj.joint_names + tuple(joints[j] for j in missing),
                   points=points)


def _mapping(names: tuple, joints: tuple) -> list:
    """``mapping(t1, t2)`` of ``trajectory.hpp``: index in ``joints`` of each name, or []."""
    if len(names) > len(joints) or any(name not in joints for name in names):
        return []
    return [joints.index(name) for name in names]


def sort_to_local_joint_order(traj: JointTrajectory, joints: tuple,
                              buffer: np.ndarray) -> JointTrajectory:
    """``sort_to_local_joint_order``: every point's fields to the controller's joint order.

    As in JTC, ``joint_names`` keep the message's order, a field of the wrong
    size is left as it is, and the output goes through one buffer that lives
    across calls (JTC's ``static std::vector<double> output``): with a repeated
    name, the joint nobody names keeps whatever the buffer last held.

    Args:
        traj: a message naming every controller joint (after :func:`fill_partial_goal`).
        joints: the controller's joints, ``n`` names.
        buffer: ``(n,)`` the persistent output buffer; updated in place.
    """
    order = _mapping(traj.joint_names, joints)

    def remap(values: tuple) -> tuple:
        if not values or len(values) != len(order):
            return values
        for index, target in enumerate(order):
            buffer[target] = values[index]
        return as_floats(buffer)

    return replace(traj, points=tuple(
        replace(p, positions=remap(p.positions), velocities=remap(p.velocities),
                accelerations=remap(p.accelerations), effort=remap(p.effort))
        for p in traj.points))
