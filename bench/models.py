"""The robots of the benchmark: example-robot-data arms, bundled robots and snakes.

Every robot is a :class:`RobotCase`: a URDF file (peers such as ikpy need a
path), its text (TRAC-IK and pinocchio take a string), the chain ends, and our
:class:`blind_search_ik.Chain` cut from it, which judges every answer.
"""

from __future__ import annotations

import importlib.metadata
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from blind_search_ik import load_chain
from blind_search_ik.core.robots import ROBOTS, robot_path

# example-robot-data: (case name, file inside its robots/ share dir, base, tip).
ERD_ROBOTS = (
    ("erd_ur5", "ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    ("erd_panda", "panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp"),
    ("erd_z1", "z1_description/urdf/z1.urdf", "link00", "link06"),
    ("erd_xarm7", "xarm_description/urdf/xarm7.urdf", "link_base", "link7"),
    ("erd_kinova", "kinova_description/robots/kinova.urdf", "j2s6s200_link_base",
     "j2s6s200_end_effector"),  # 3 continuous joints
    ("erd_pr2_arm", "pr2_description/urdf/pr2.urdf", "torso_lift_link", "r_wrist_roll_link"),
    ("erd_baxter_arm", "baxter_description/urdf/baxter.urdf", "torso", "right_hand_link"),
    ("erd_ur3", "ur_description/urdf/ur3_robot.urdf", "base_link", "tool0"),
    ("erd_ur10", "ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    ("erd_tiago_arm", "tiago_description/robots/tiago_no_hand.urdf", "torso_lift_link",
     "arm_7_link"),
    ("erd_tiago_pro_arm", "tiago_pro_description/robots/tiago_pro.urdf", "torso_lift_link",
     "arm_left_7_link"),
    ("erd_talos_arm", "talos_data/robots/talos_reduced.urdf", "torso_2_link",
     "arm_left_7_link"),
    ("erd_g1_arm", "g1_description/urdf/g1_29dof_rev_1_0.urdf", "torso_link",
     "left_wrist_yaw_link"),
    ("erd_icub_arm", "icub_description/robots/icub.urdf", "chest", "l_hand"),
    ("erd_romeo_arm", "romeo_description/urdf/romeo_small.urdf", "torso", "l_wrist"),
    ("erd_centauro_arm", "centauro_description/urdf/centauro.urdf", "torso_2", "arm1_6"),
)
BUNDLED = ("paper_leg", "ur5", "panda", "gantry", "snake12")
CASE_ORDER = tuple(r[0] for r in ERD_ROBOTS) + BUNDLED + ("snake20",)  # seeds the targets
SNAKE_LINK, SNAKE_LIMIT = 0.08, 1.5


@dataclass(frozen=True, eq=False)
class RobotCase:
    """One robot as every peer sees it.

    Attributes:
        name: short name used in the tables.
        source: where the URDF comes from (for the report).
        urdf_path: path of the URDF file.
        urdf_text: its XML text.
        base: base link; targets are expressed in this frame.
        tip: tip link.
        chain: our chain ``base -> tip``; the judge's FK.
        elements: ``[base, joint, link, ..., joint, tip]``, the URDF path
            from base to tip (ikpy's ``base_elements``).
    """

    name: str
    source: str
    urdf_path: str
    urdf_text: str
    base: str
    tip: str
    chain: Chain
    elements: tuple


def urdf_elements(urdf_text: str, base: str, tip: str) -> tuple:
    """The alternating link/joint path ``base -> tip`` of a URDF.

    Raises:
        ValueError: if ``tip`` does not descend from ``base``.
    """
    root = ET.fromstring(urdf_text)
    parent_of = {}
    for joint in root.findall("joint"):
        parent_of[joint.find("child").attrib["link"]] = (joint.attrib["name"],
                                                         joint.find("parent").attrib["link"])
    path, link = [tip], tip
    while link != base:
        if link not in parent_of:
            raise ValueError(f"link {tip!r} does not descend from {base!r}")
        joint, link = parent_of[link]
        path += [joint, link]
    return tuple(reversed(path))


def make_case(name: str, source: str, path: str, base: str, tip: str) -> RobotCase:
    """Load a URDF file into a :class:`RobotCase`."""
    with open(path, "r", encoding="utf-8") as f:
        text = f.read()
    return RobotCase(name, source, path, text, base, tip, load_chain(text, base, tip),
                     urdf_elements(text, base, tip))


def erd_robot_dir() -> str:
    """The ``robots`` share directory of the installed example-robot-data.

    Raises:
        LookupError: if example-robot-data is not installed.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise LookupError("example-robot-data is not installed") from None
    for f in dist.files or ():
        p = str(f).replace("\\", "/")
        if p.endswith(ERD_ROBOTS[0][1]):
            full = str(dist.locate_file(f))
            return full[: -len(ERD_ROBOTS[0][1])].rstrip("/")
    raise LookupError("example-robot-data has no ur5_robot.urdf in its files")


def snake_urdf(n: int) -> str:
    """URDF text of an ``n``-joint snake shaped like the bundled ``snake12``.

    Revolute joints with axes alternating z and y, 0.08 m links, limits
    +-1.5 rad, a 0.05 m mount; ``snake_urdf(12)`` has the kinematics of
    ``blind_search_ik/robots/snake12.urdf``.
    """
    out = ['<?xml version="1.0"?>', f'<robot name="snake{n}">', '  <link name="snake_base"/>',
           '  <link name="snake_mount"/>']
    out += [f'  <link name="snake_link{i}"/>' for i in range(1, n + 1)]
    out += ['  <link name="snake_tip"/>',
            '  <joint name="snake_mount_fixed" type="fixed">',
            '    <parent link="snake_base"/>', '    <child link="snake_mount"/>',
            '    <origin xyz="0 0 0.05" rpy="0 0 0"/>', '  </joint>']
    for i in range(1, n + 1):
        parent = "snake_mount" if i == 1 else f"snake_link{i - 1}"
        x = 0.0 if i == 1 else SNAKE_LINK
        axis = "0 0 1" if i % 2 else "0 1 0"
        out += [f'  <joint name="snake_joint{i}" type="revolute">',
                f'    <parent link="{parent}"/>', f'    <child link="snake_link{i}"/>',
                f'    <origin xyz="{x} 0 0" rpy="0 0 0"/>', f'    <axis xyz="{axis}"/>',
                f'    <limit lower="{-SNAKE_LIMIT}" upper="{SNAKE_LIMIT}" effort="10" '
                'velocity="2.0"/>', '  </joint>']
    out += ['  <joint name="snake_tip_fixed" type="fixed">',
            f'    <parent link="snake_link{n}"/>', '    <child link="snake_tip"/>',
            f'    <origin xyz="{SNAKE_LINK} 0 0" rpy="0 0 0"/>', '  </joint>', '</robot>']
    return "\n".join(out) + "\n"


def snake_case(n: int, out_dir: str) -> RobotCase:
    """Write ``snake{n}.urdf`` into ``out_dir`` and load it."""
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, f"snake{n}.urdf")
    with open(path, "w", encoding="utf-8") as f:
        f.write(snake_urdf(n))
    return make_case(f"snake{n}", "generated (bench/models.py)", path, "snake_base",
                     "snake_tip")


def benchmark_robots(urdf_dir: str, names=None):
    """The robots of the main workloads.

    Args:
        urdf_dir: where generated URDF files are written.
        names: optional subset of case names.

    Returns:
        ``(cases, notes)``: the loaded cases and one note per robot that
        could not be loaded (for example without example-robot-data).
    """
    cases, notes = [], []
    try:
        erd = erd_robot_dir()
        version = importlib.metadata.version("example-robot-data")
        for name, rel, base, tip in ERD_ROBOTS:
            try:
                cases.append(make_case(name, f"example-robot-data {version}: {rel}",
                                       os.path.join(erd, rel), base, tip))
            except (OSError, ValueError) as exc:  # URDFError is a ValueError
                notes.append(f"{name} not loaded: {type(exc).__name__}: {exc}")
    except LookupError as exc:
        notes.append(f"example-robot-data robots skipped: {exc}")
    for name in BUNDLED:
        spec = ROBOTS[name]
        cases.append(make_case(name, f"bundled: blind_search_ik/robots/{spec.file}",
                               robot_path(name), spec.base_link, spec.tip_link))
    cases.append(snake_case(20, urdf_dir))
    if names:
        unknown = set(names) - {c.name for c in cases}
        notes += [f"unknown or unavailable robot {u!r}" for u in sorted(unknown)]
        cases = [c for c in cases if c.name in names]
    return cases, notes
