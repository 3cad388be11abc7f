"""Bundled robot models: the paper's Fig. 1 leg and a few test arms, as URDF files.

The URDF files live in ``blind_search_ik/core/robots/``. ``paper_leg.urdf`` is
generated from :data:`PAPER_LEG_DH` by :func:`dh_to_urdf`; regenerate it with
``python -c "from blind_search_ik.core.robots import write_paper_leg_urdf as w; w()"``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .chain import ROTARY
from .dh import dh_to_urdf
from .urdf import load_chain

ROBOT_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "robots")

# A tool pointing straight down (tip z along base -z): the demo's, the load
# tool's and the tests' target orientation.
TOOL_DOWN = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

# Link lengths [m] of the paper's Fig. 1 leg; l3*cos(theta3) + l2 = 0 at theta3 = +-132.4 deg.
PAPER_LEG_PARAMS = {"l1": 0.05, "l2": 0.0674, "l3": 0.1, "d2": 0.03}

# Standard D-H rows (A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)) whose product gives eqs 1-3:
#   x = c1 c2 (l3 c3 + l2) + s1 (d2 - l3 s3) + l1 c1
#   y = s1 c2 (l3 c3 + l2) - c1 (d2 - l3 s3) + l1 s1
#   z = s2 (l3 c3 + l2)
PAPER_LEG_DH = [
    {"name": "theta1", "type": ROTARY, "a": PAPER_LEG_PARAMS["l1"], "alpha": np.pi / 2,
     "d": 0.0, "theta": 0.0, "lower": -np.pi / 2, "upper": np.pi / 2, "velocity": 2.0},
    {"name": "theta2", "type": ROTARY, "a": PAPER_LEG_PARAMS["l2"], "alpha": -np.pi / 2,
     "d": PAPER_LEG_PARAMS["d2"], "theta": 0.0, "lower": -np.pi / 2, "upper": np.pi / 2,
     "velocity": 2.0},
    {"name": "theta3", "type": ROTARY, "a": PAPER_LEG_PARAMS["l3"], "alpha": 0.0,
     "d": 0.0, "theta": 0.0, "lower": np.radians(-150.0), "upper": np.radians(30.0),
     "velocity": 2.0},
]


@dataclass(frozen=True)
class RobotSpec:
    """A bundled robot: its URDF file (in ``blind_search_ik/robots/``) and chain ends."""

    name: str
    file: str
    base_link: str
    tip_link: str
    description: str


ROBOTS = {
    spec.name: spec for spec in (
        RobotSpec("paper_leg", "paper_leg.urdf", "leg_base", "foot",
                  "3-DOF leg of the paper's Fig. 1 (eqs 1-3); singular curve at theta3 = "
                  "+-132.4 deg"),
        RobotSpec("ur5", "ur5.urdf", "base_link", "tool0", "UR5-like 6-DOF industrial arm"),
        RobotSpec("panda", "panda.urdf", "panda_link0", "panda_hand_tcp",
                  "Franka-Panda-like 7-DOF redundant arm, mimic finger joints off the chain"),
        RobotSpec("gantry", "gantry.urdf", "gantry_base", "tool",
                  "6-DOF gantry: three sliding joints (x, y, z) and a 3-revolute wrist"),
        RobotSpec("snake12", "snake12.urdf", "snake_base", "snake_tip",
                  "12-joint snake, axes alternating z and y, 0.08 m links"),
    )
}

DEFAULT_ROBOT = "ur5"


def robot_spec(name: str) -> RobotSpec:
    """Return the :class:`RobotSpec` of a bundled robot.

    Raises:
        ValueError: for an unknown name; the message lists the known names.
    """
    try:
        return ROBOTS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown robot {name!r}; known robots: {', '.join(ROBOTS)}") from None


def robot_path(name: str) -> str:
    """Absolute path of a bundled robot's URDF file."""
    return os.path.join(ROBOT_DIR, robot_spec(name).file)


def robot_urdf(name: str) -> str:
    """URDF XML text of a bundled robot."""
    with open(robot_path(name), "r", encoding="utf-8") as f:
        return f.read()


def load_robot(name: str = DEFAULT_ROBOT):
    """Load a bundled robot's chain.

    Returns:
        ``(Chain, RobotSpec)``.
    """
    spec = robot_spec(name)
    return load_chain(robot_path(name), spec.base_link, spec.tip_link), spec


def paper_leg_urdf() -> str:
    """URDF text of the paper's Fig. 1 leg, as stored in ``robots/paper_leg.urdf``."""
    spec = ROBOTS["paper_leg"]
    return dh_to_urdf(PAPER_LEG_DH, "paper_leg", spec.base_link, spec.tip_link)


def write_paper_leg_urdf(path: str | None = None) -> str:
    """Regenerate ``robots/paper_leg.urdf`` (or write to ``path``); returns the path."""
    path = path or robot_path("paper_leg")
    with open(path, "w", encoding="utf-8") as f:
        f.write(paper_leg_urdf())
    return path
