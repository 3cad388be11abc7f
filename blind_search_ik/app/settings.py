"""The node's own settings (beyond the search's): a typed dataclass and its table.

:data:`NODE_SPEC` is the one table of the node's own parameters (default,
range, unit, description); ``ros.params`` builds the ROS descriptors from it
and :class:`NodeSettings` holds the values the node's logic uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..core.robots import DEFAULT_ROBOT, ROBOTS

MODES = ("direct", "servo")
# Default of a parameter that is a list of floats and starts unset.
DOUBLE_ARRAY = "double array"

# name -> (default, lower, upper, unit, description); lower None for str/bool/arrays.
NODE_SPEC = {
    "robot": ("", None, None, "-", f"bundled robot ({', '.join(ROBOTS)}); used when "
              "robot_description and urdf_path are empty. All three empty: start on "
              f"{DEFAULT_ROBOT} and switch to the robot_description topic's robot"),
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
    "velocity_limit_scale": (1.0, 0.0, 1.0, "-", "servo: fraction of the URDF velocity "
                             "limits a joint may use per setpoint; 0 turns the cap off"),
    "servo_linear_speed": (0.25, 1e-4, 10.0, "m/s", "servo: tip speed along the line"),
    "servo_angular_speed": (1.0, 1e-4, 50.0, "rad/s", "servo: tip rotation speed"),
    "use_joint_states": (False, None, None, "-", "seed solves and frame transforms from the "
                         "joint_states topic (matched by joint name)"),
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
        servo_linear_speed: tip speed along the servo line [m/s].
        servo_angular_speed: tip rotation speed [rad/s].
        use_joint_states: seed from the measured joints.
        initial_positions: ``n`` joints before the first setpoint [rad or m];
            empty: mid-limits.
    """

    mode: str = "direct"
    control_rate: float = 50.0
    velocity_limit_scale: float = 1.0
    servo_linear_speed: float = 0.25
    servo_angular_speed: float = 1.0
    use_joint_states: bool = False
    initial_positions: tuple = ()

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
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

    @classmethod
    def from_values(cls, values: dict) -> "NodeSettings":
        """The settings among parameter values keyed by name (others are ignored)."""
        return cls(**{f.name: values[f.name] for f in fields(cls) if f.name in values})
