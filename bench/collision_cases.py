"""The arms and scenes of ``bench/collisions.py``: example-robot-data arms with meshes.

Each arm is an example-robot-data URDF whose collision geometry is STL meshes (and a
few primitives), checked with the pairs its example-robot-data SRDF leaves enabled, as
MoveIt does with a robot's SRDF. Mesh URIs (``package://example-robot-data/robots/...``)
are resolved by the project's mesh resolution: the share directory of the installed
wheel is the ``mesh_path`` root.

Not here: TIAGo and Kinova (their collision meshes are COLLADA ``.dae``, which
``load_geometry`` refuses without pycollada), iiwa (not in example-robot-data 6.0.0).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass

import models
from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.scene import load_obstacles

# name -> (URDF inside the robots dir, base, tip, SRDF inside the robots dir, pairs the
# bench disables on top of the SRDF's)
_UR5 = ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0",
        "ur_description/srdf/ur5.srdf")
ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp",
              "panda_description/srdf/panda.srdf", ()),
    "ur5": _UR5 + ((),),
    # ee_link is a 1 cm box on the flange, 19.8 mm from wrist_2_link in every posture;
    # the proxies put it within the 1 cm margin, so on "ur5" the term is never met
    "ur5_no_ee": _UR5 + ((("ee_link", "wrist_1_link"), ("ee_link", "wrist_2_link"),
                          ("ee_link", "wrist_3_link")),),
}
# a table in front of the arm, its top 5 cm under the base, and two boxes on it
TABLE = {"table": {"type": "box", "size": [0.8, 1.2, 0.04], "xyz": [0.55, 0.0, -0.07]},
         "box_a": {"type": "box", "size": [0.15, 0.15, 0.2], "xyz": [0.45, 0.3, 0.05]},
         "box_b": {"type": "box", "size": [0.1, 0.3, 0.3], "xyz": [0.5, -0.35, 0.1]}}
SCENES = {"alone": {}, "table": TABLE}


@dataclass
class ArmCase:
    """One arm: the peers' robot case, its geometry, and the source files."""

    name: str
    case: models.RobotCase
    geometry: object
    srdf: str  # its text
    version: str

    def checker(self, scene: str, margin: float) -> CollisionChecker:
        """The exact/proxy checker of this arm in ``scene`` (a key of :data:`SCENES`)."""
        return CollisionChecker(self.geometry, self.case.chain, margin,
                                load_obstacles(SCENES[scene]), srdf=self.srdf)


def srdf_text(path: str, extra) -> str:
    """The SRDF file's text with ``<disable_collisions>`` added for the ``extra`` pairs."""
    with open(path, "r", encoding="utf-8") as f:
        text = f.read()
    lines = "".join(f'  <disable_collisions link1="{a}" link2="{b}" reason="bench"/>\n'
                    for a, b in extra)
    cut = text.rindex("</robot>")
    return text[:cut] + lines + text[cut:]


def load_arms(names):
    """``(cases, notes)``: the arms that load, and one note per arm that does not."""
    import importlib.metadata

    cases, notes = [], []
    try:
        robots = models.erd_robot_dir()
    except LookupError as exc:
        return [], [f"example-robot-data arms skipped: {exc}"]
    share = os.path.dirname(os.path.dirname(robots))  # .../share: holds example-robot-data/
    version = importlib.metadata.version("example-robot-data")
    for name in names:
        if name not in ARMS:
            notes.append(f"{name}: unknown arm; known: {', '.join(ARMS)}")
            continue
        rel, base, tip, srdf, extra = ARMS[name]
        path = os.path.join(robots, rel)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # dropped elements are listed below
            geometry = load_geometry(path, mesh_path=[share])
        if geometry.warnings:
            notes += [f"{name}: {w}" for w in geometry.warnings]
        case = models.make_case(name, f"example-robot-data {version}: {rel}", path, base, tip)
        cases.append(ArmCase(name, case, geometry, srdf_text(os.path.join(robots, srdf), extra),
                             version))
    return cases, notes
