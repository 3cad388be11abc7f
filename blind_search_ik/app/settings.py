"""The node's own settings (beyond the search's): a typed dataclass and its table.

:data:`NODE_SPEC` is the one table of the node's own parameters (default,
range, unit, description); ``ros.params`` builds the ROS descriptors from it
and :class:`NodeSettings` holds the values the node's logic uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..core.robots import ROBOTS
from .commands import COMMAND_TYPES

MODES = ("direct", "servo")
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
                             "no command may exceed, in every mode and output type. "
                             "WARNING: 0 turns every cap off, so a far solution goes out "
                             "as one unbounded jump: for pure IK use, never on hardware"),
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
    "use_joint_states": (False, None, None, "-", "seed solves, frame transforms and the start "
                         "of every motion from the joint_states topic (matched by joint "
                         "name); targets before the first complete message are refused. "
                         "With real hardware, always turn this on"),
    "joint_states_timeout": (1.0, 0.0, 60.0, "s", "with use_joint_states: joint states older "
                             "than this pause the motion (the last command holds) and raise "
                             "the flag; fresh ones resume it. 0: never stale"),
    "command_out_type": ("joint_state", None, None, "-", "message type of the commands "
                         "(moveit_servo's name): 'joint_state' sensor_msgs/JointState, "
                         "'trajectory' trajectory_msgs/JointTrajectory (for "
                         "joint_trajectory_controller), 'multi_array' std_msgs/"
                         "Float64MultiArray in command_joints order (for "
                         "forward_position_controller)"),
    "command_out_topic": ("joint_setpoints", None, None, "-", "topic of the commands"),
    "command_joints": (STRING_ARRAY, None, None, "-", "joint order of the commands (the "
                       "controller's 'joints' parameter); unset or []: chain order. Each "
                       "chain joint exactly once"),
    "initial_positions": (DOUBLE_ARRAY, None, None, "rad or m",
                          "joints before the first setpoint, base to tip; unset or []: "
                          "mid-limits"),
}
MODEL_PARAMS = ("robot", "robot_description", "urdf_path", "base_link", "tip_link")


@dataclass(frozen=True)
class NodeSettings:
    """What the node's logic needs of its parameters (see :data:`NODE_SPEC`).

    Attributes:
        mode: ``"direct"`` or ``"servo"``.
        control_rate: servo setpoint rate [Hz].
        velocity_limit_scale: fraction of the URDF velocity limits [-]; 0: no cap.
        acceleration_time: time to reach the velocity cap from rest [s]; 0: no ramp.
        servo_linear_speed: tip speed along the servo line [m/s].
        servo_angular_speed: tip rotation speed [rad/s].
        servo_timeout: longest servo run [s], in control periods; 0: no bound.
        use_joint_states: seed from the measured joints.
        joint_states_timeout: joint states older than this are stale [s]; 0: never.
        initial_positions: ``n`` joints before the first setpoint [rad or m];
            empty: mid-limits.
        command_out_type: one of :data:`commands.COMMAND_TYPES`.
        command_joints: output joint order; empty: chain order.
    """

    mode: str = "direct"
    control_rate: float = 50.0
    velocity_limit_scale: float = 1.0
    acceleration_time: float = 0.2
    servo_linear_speed: float = 0.25
    servo_angular_speed: float = 1.0
    servo_timeout: float = 60.0
    use_joint_states: bool = False
    joint_states_timeout: float = 1.0
    initial_positions: tuple = ()
    command_out_type: str = "joint_state"
    command_joints: tuple = ()

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.command_out_type not in COMMAND_TYPES:
            raise ValueError(f"command_out_type must be one of {COMMAND_TYPES}, got "
                             f"{self.command_out_type!r}")
        for f in fields(self):
            spec = NODE_SPEC[f.name]
            if spec[1] is None:
                continue
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and math.isfinite(value) and spec[1] <= value <= spec[2]):
                raise ValueError(f"{f.name} must be in [{spec[1]}, {spec[2]}] {spec[3]}, "
                                 f"got {value!r}")
        object.__setattr__(self, "initial_positions",
                           tuple(float(v) for v in (self.initial_positions or ())))
        object.__setattr__(self, "command_joints",
                           tuple(str(v) for v in (self.command_joints or ())))

    @classmethod
    def from_values(cls, values: dict) -> "NodeSettings":
        """The settings among parameter values keyed by name (others are ignored)."""
        return cls(**{f.name: values[f.name] for f in fields(cls) if f.name in values})
