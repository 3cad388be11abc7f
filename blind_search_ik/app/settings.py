"""The node's own settings (beyond the search's): a typed dataclass and its table.

:data:`NODE_SPEC` is the one table of the node's own parameters (default,
range, unit, description); ``ros.params`` builds the ROS descriptors from it
and :class:`NodeSettings` holds the values the node's logic uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..core.robots import ROBOTS
from .commands import COMMAND_TYPES, CONTROLLER_TYPES

MODES = ("direct", "servo")
# Default goals (app.goals builds them): of a target_pose message, of a target_point message.
TARGET_GOALS = ("pose", "position", "free_axis", "axis_bounds", "look_at")
POINT_GOALS = ("position", "look_at")
JOINT_STATE_USES = ("auto", "true", "false")
# Defaults of parameters that are lists (of floats, of strings) and start unset.
DOUBLE_ARRAY = "double array"
STRING_ARRAY = "string array"

# name -> (default, lower, upper, unit, description); lower None for str/bool/arrays.
NODE_SPEC = {
    "robot": ("", None, None, "-", f"bundled robot ({', '.join(ROBOTS)}); used when "
              "robot_description and urdf_path are empty. All three empty: no robot until "
              "the robot_description topic brings one; targets before that are refused "
              "(flag raised, 'no robot model yet')"),
    "robot_description": ("", None, None, "-", "URDF XML text, as robot_state_publisher "
                          "takes it; wins over urdf_path and robot"),
    "urdf_path": ("", None, None, "-", "URDF file path; used when robot_description is empty"),
    "base_link": ("", None, None, "-", "chain base link, the frame targets are solved in; "
                  "empty: the bundled robot's, or the URDF root"),
    "tip_link": ("", None, None, "-", "chain tip link driven to the target; empty: the "
                 "bundled robot's, or the last link before the URDF tree branches"),
    "mode": ("direct", None, None, "-", "'direct': publish only the final solution; "
             "'servo': stream velocity-limited setpoints along a straight line at "
             "control_rate"),
    "control_rate": (50.0, 1.0, 1000.0, "Hz", "servo setpoint rate; the period is the dt "
                     "of the velocity cap"),
    "velocity_limit_scale": (1.0, 0.0, 1.0, "-", "fraction of the URDF velocity limits "
                             "no command may exceed, in every mode and output type; in "
                             "(0, 1] (0 is refused: for pure IK use command_out_type none)"),
    "default_velocity_limit": (0.0, 0.0, 1000.0, "rad/s or m/s", "velocity limit of the "
                               "joints whose URDF gives none (no <limit>, or velocity 0), "
                               "unless velocity_limits names them; 0: unset, and commanding "
                               "such a joint is refused"),
    "velocity_limits": (STRING_ARRAY, None, None, "-", "per-joint velocity limits "
                        "'joint=value' [rad/s or m/s] for joints whose URDF gives none, or to "
                        "lower a URDF limit (a value above the URDF's is refused)"),
    "max_joint_displacement": (1.0, 0.0, 100.0, "rad or m", "direct mode: an answer that "
                               "moves any joint further than this from the measured (or last "
                               "commanded) joints is refused with the flag raised, and "
                               "nothing moves; 0: no bound (never with hardware)"),
    "max_target_age": (1.0, 0.0, 3600.0, "s", "a target whose header stamp is set and older "
                       "than this (node clock) is refused as a stale target; a zero stamp "
                       "means now; 0: no bound"),
    "acceleration_time": (0.2, 0.0, 10.0, "s", "streamed motions (servo, and direct steps) "
                          "ramp up and down: a joint takes this long to reach its velocity "
                          "cap from rest, so no step of the commanded velocity exceeds "
                          "cap / acceleration_time x period (URDF has no acceleration "
                          "limits); 0 turns the ramp off"),
    "servo_linear_speed": (0.25, 1e-4, 10.0, "m/s", "servo: tip speed along the line"),
    "servo_angular_speed": (1.0, 1e-4, 50.0, "rad/s", "servo: tip rotation speed"),
    "servo_timeout": (60.0, 0.0, 3600.0, "s", "servo: a run that has not reached its target "
                      "after this long (counted in control periods; periods paused by stale "
                      "joint_states do not count) ends with the flag raised (TIMED_OUT), the "
                      "last command holding; 0: no bound"),
    "use_joint_states": ("auto", None, None, "-", "the measured joints (joint_states topic, "
                         "matched by name) seed solves and frame transforms and start every "
                         "motion. 'auto': required for the controller outputs (trajectory, "
                         "multi_array: targets are refused until a complete message "
                         "arrives); joint_state and none outputs run open loop from "
                         "initial_positions until joint states arrive, then follow them. "
                         "'true': required for every output. 'false': never read (a WARN "
                         "at start; simulation with no controller only)"),
    "joint_states_timeout": (1.0, 0.0, 60.0, "s", "joint states older than this (by "
                             "header.stamp when set, else by arrival) are stale: targets are "
                             "refused, a motion brakes to rest and holds with the flag "
                             "raised, and resumes from rest once they are fresh. 0: never "
                             "stale"),
    "command_out_type": ("joint_state", None, None, "-", "message type of the commands "
                         "(moveit_servo's name): 'joint_state' sensor_msgs/JointState, "
                         "'trajectory' trajectory_msgs/JointTrajectory (for "
                         "joint_trajectory_controller), 'multi_array' std_msgs/"
                         "Float64MultiArray in command_joints order (for "
                         "forward_position_controller), 'none': no commands (pure IK: answers "
                         "on ik_result and ik_error only)"),
    "command_out_topic": ("joint_setpoints", None, None, "-", "topic of the commands"),
    "command_joints": (STRING_ARRAY, None, None, "-", "joint order of the commands (the "
                       "controller's 'joints' parameter); unset or []: chain order. Each "
                       "chain joint exactly once; joints outside the chain (a gripper, a "
                       "torso) may be listed too and are held at their measured positions"),
    "initial_positions": (DOUBLE_ARRAY, None, None, "rad or m",
                          "joints before the first setpoint, base to tip; unset or []: "
                          "mid-limits"),
    "goal": ("pose", None, None, "-", "goal of a target_pose message, for goal_link: 'pose' "
             "(at the pose), 'position' (its origin at the position, any orientation), "
             "'free_axis' (its goal_axis along the target's same axis, the rotation about it "
             "free), 'axis_bounds' (within goal_position_bounds and goal_rotation_bounds in "
             "the target frame), 'look_at' (its goal_axis pointing at the target's position); "
             "mode servo takes 'pose' only. Tolerances: etol and orientation_tolerance"),
    "goal_link": ("", None, None, "-", "the chain link the goals of target_pose and "
                  "target_point apply to; empty: the chain's tip"),
    "goal_axis": (DOUBLE_ARRAY, None, None, "-", "goal free_axis and look_at: the axis [x, y, "
                  "z] in goal_link's frame (a tool axis, normalised; zero is refused); unset "
                  "or []: [0, 0, 1]"),
    "goal_position_bounds": (DOUBLE_ARRAY, None, None, "m", "goal axis_bounds: half-widths "
                             "[x, y, z] of a box about the target position, in the target "
                             "frame (.inf: free); required by goal axis_bounds"),
    "goal_rotation_bounds": (DOUBLE_ARRAY, None, None, "rad", "goal axis_bounds: bounds [x, "
                             "y, z] of the rotation vector from the target to goal_link, in "
                             "the target frame (.inf: free); required by goal axis_bounds"),
    "target_point_goal": ("position", None, None, "-", "goal of a target_point message "
                          "(geometry_msgs/PointStamped), for goal_link: 'position' (its origin "
                          "at the point) or 'look_at' (its goal_axis pointing at the point); "
                          "mode direct only"),
}
MODEL_PARAMS = ("robot", "robot_description", "urdf_path", "base_link", "tip_link")


def joint_state_use(value) -> str:
    """``use_joint_states`` as one of :data:`JOINT_STATE_USES` (a bool is taken too)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    text = str(value).strip().lower()
    if text not in JOINT_STATE_USES:
        raise ValueError(f"use_joint_states must be one of {JOINT_STATE_USES} (or a bool), "
                         f"got {value!r}")
    return text


def velocity_limit_entries(entries) -> dict:
    """``velocity_limits`` entries ``'joint=value'`` as name -> value [rad/s or m/s].

    Raises:
        ValueError: for an entry that is not ``name=positive number``, or a repeated name.
    """
    out = {}
    for entry in entries or ():
        name, sep, text = str(entry).partition("=")
        name = name.strip()
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not sep or not name or not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"velocity_limits: {entry!r} is not 'joint=value' with a "
                             f"positive value [rad/s or m/s]")
        if name in out:
            raise ValueError(f"velocity_limits: joint {name!r} is given twice")
        out[name] = value
    return out


@dataclass(frozen=True)
class NodeSettings:
    """What the node's logic needs of its parameters (see :data:`NODE_SPEC`).

    Attributes:
        mode: ``"direct"`` or ``"servo"``.
        control_rate: servo setpoint rate [Hz].
        velocity_limit_scale: fraction of the URDF velocity limits [-], in (0, 1].
        default_velocity_limit: limit of joints the URDF gives none [rad/s or m/s]; 0: unset.
        velocity_limits: ``'joint=value'`` entries [rad/s or m/s].
        max_joint_displacement: largest joint move of a direct answer [rad or m]; 0: none.
        max_target_age: oldest stamped target taken [s]; 0: no bound.
        acceleration_time: time to reach the velocity cap from rest [s]; 0: no ramp.
        servo_linear_speed: tip speed along the servo line [m/s].
        servo_angular_speed: tip rotation speed [rad/s].
        servo_timeout: longest servo run [s], in control periods; 0: no bound.
        use_joint_states: ``"auto"``, ``"true"`` or ``"false"`` (:func:`joint_state_use`).
        joint_states_timeout: joint states older than this are stale [s]; 0: never.
        initial_positions: ``n`` joints before the first setpoint [rad or m];
            empty: mid-limits.
        command_out_type: one of :data:`commands.COMMAND_TYPES`.
        command_joints: output joint order; empty: chain order.
        goal: default goal of target_pose, one of :data:`TARGET_GOALS`.
        goal_link: the link of the default goals; empty: the tip.
        goal_axis: ``(3,)`` axis of free_axis and look_at goals, link frame; empty: z.
        goal_position_bounds: ``(3,)`` [m] of an axis_bounds goal; empty: unset.
        goal_rotation_bounds: ``(3,)`` [rad] of an axis_bounds goal; empty: unset.
        target_point_goal: goal of target_point, one of :data:`POINT_GOALS`.
    """

    mode: str = "direct"
    control_rate: float = 50.0
    velocity_limit_scale: float = 1.0
    default_velocity_limit: float = 0.0
    velocity_limits: tuple = ()
    max_joint_displacement: float = 1.0
    max_target_age: float = 1.0
    acceleration_time: float = 0.2
    servo_linear_speed: float = 0.25
    servo_angular_speed: float = 1.0
    servo_timeout: float = 60.0
    use_joint_states: str = "auto"
    joint_states_timeout: float = 1.0
    initial_positions: tuple = ()
    command_out_type: str = "joint_state"
    command_joints: tuple = ()
    goal: str = "pose"
    goal_link: str = ""
    goal_axis: tuple = ()
    goal_position_bounds: tuple = ()
    goal_rotation_bounds: tuple = ()
    target_point_goal: str = "position"

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        for name, choices in (("goal", TARGET_GOALS), ("target_point_goal", POINT_GOALS)):
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} must be one of {choices}, got {getattr(self, name)!r}")
        if self.command_out_type not in COMMAND_TYPES:
            raise ValueError(f"command_out_type must be one of {COMMAND_TYPES}, got "
                             f"{self.command_out_type!r}")
        object.__setattr__(self, "use_joint_states", joint_state_use(self.use_joint_states))
        for f in fields(self):
            spec = NODE_SPEC[f.name]
            if spec[1] is None:
                continue
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and math.isfinite(value) and spec[1] <= value <= spec[2]):
                raise ValueError(f"{f.name} must be in [{spec[1]}, {spec[2]}] {spec[3]}, "
                                 f"got {value!r}")
        if not self.velocity_limit_scale > 0.0:
            raise ValueError("velocity_limit_scale must be in (0, 1]: 0 would turn every "
                             "velocity cap off (for pure IK use command_out_type none), got "
                             f"{self.velocity_limit_scale!r}")
        object.__setattr__(self, "initial_positions",
                           tuple(float(v) for v in (self.initial_positions or ())))
        object.__setattr__(self, "command_joints",
                           tuple(str(v) for v in (self.command_joints or ())))
        object.__setattr__(self, "velocity_limits",
                           tuple(str(v) for v in (self.velocity_limits or ())))
        for name in ("goal_axis", "goal_position_bounds", "goal_rotation_bounds"):
            object.__setattr__(self, name, tuple(float(v) for v in (getattr(self, name) or ())))
        object.__setattr__(self, "goal_link", str(self.goal_link).strip())
        velocity_limit_entries(self.velocity_limits)

    @property
    def measured_required(self) -> bool:
        """Targets are refused until the joints are measured (``true``, or ``auto`` with a
        controller output)."""
        return self.use_joint_states == "true" or (
            self.use_joint_states == "auto" and self.command_out_type in CONTROLLER_TYPES)

    @property
    def reads_joint_states(self) -> bool:
        """The joint_states topic is read (``auto`` or ``true``)."""
        return self.use_joint_states != "false"

    @classmethod
    def from_values(cls, values: dict) -> "NodeSettings":
        """The settings among parameter values keyed by name (others are ignored)."""
        return cls(**{f.name: values[f.name] for f in fields(cls) if f.name in values})
