"""Robot set-up for the node, with no ROS import: which robot, which chain, where to start.

:func:`load_robot_setup` picks the robot model from the node's parameters (URDF
text, URDF file, bundled robot, or a ``robot_description`` message) and cuts
the chain out of it. With none of them there is no robot: the node never
falls back to a bundled arm on its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.chain import Chain
from ..core.robots import robot_path, robot_spec
from ..core.urdf import RobotModel, URDFError


def root_link(model: RobotModel) -> str:
    """The link that is no joint's child (the URDF root)."""
    children = {j.child for j in model.joints.values()}
    roots = [link for link in model.links if link not in children]
    if len(roots) != 1:
        raise URDFError(f"the URDF must have exactly one root link, found {roots}")
    return roots[0]


def default_tip(model: RobotModel, base_link: str) -> str:
    """The last link below ``base_link`` before the tree branches or ends.

    Walks down from ``base_link`` while exactly one child subtree holds a
    movable joint (mimic joints count), then along fixed joints while there is
    exactly one child. For example a UR arm gives its last wrist link (tool0
    and ee_link branch off there), a Panda-like arm its hand (where the two
    fingers branch off), and a plain chain its last link.
    """
    kids = {}
    for j in model.joints.values():
        kids.setdefault(j.parent, []).append(j)

    def moves(link: str) -> bool:
        return any(j.type != "fixed" or moves(j.child) for j in kids.get(link, []))

    link = base_link
    while True:
        children = kids.get(link, [])
        moving = [j for j in children if j.type != "fixed" or moves(j.child)]
        if len(moving) == 1:
            link = moving[0].child
        elif not moving and len(children) == 1:
            link = children[0].child
        else:
            return link


@dataclass(frozen=True)
class RobotSetup:
    """A robot model, the chain cut out of it, and where they came from.

    Attributes:
        model: the parsed URDF.
        chain: the serial chain ``base_link -> tip_link``.
        label: short text for logs and diagnostics (robot name and chain ends).
        source: ``"robot_description"``, ``"urdf_path"``, ``"robot"`` or ``"topic"``.
        name: the robot's name (the bundled name, or the URDF's ``<robot name>``),
            the diagnostics' ``hardware_id``.
    """

    model: RobotModel
    chain: Chain
    label: str
    source: str
    name: str = ""


def load_robot_setup(robot: str = "", robot_description: str = "", urdf_path: str = "",
                     base_link: str = "", tip_link: str = "",
                     topic_xml: str | None = None) -> RobotSetup | None:
    """Load the robot the node's parameters ask for.

    The first of these that is set wins: ``robot_description`` (URDF XML),
    ``urdf_path``, ``robot`` (a bundled robot), ``topic_xml`` (the last
    ``robot_description`` message). With none of them there is no robot
    (None): a bundled arm is used only when asked for by name.
    ``base_link`` / ``tip_link`` override the chain ends; when empty, a
    bundled robot uses its own ends and a URDF uses its root and
    :func:`default_tip`.

    Returns:
        The set-up, or None when nothing names a robot yet.

    Raises:
        URDFError: for an unreadable URDF or chain ends that do not form a chain.
        ValueError: for an unknown bundled robot.
    """
    if robot_description.strip():
        xml, source = robot_description, "robot_description"
    elif urdf_path.strip():
        xml, source = urdf_path, "urdf_path"
    elif robot.strip():
        return _bundled(robot.strip(), base_link, tip_link, "robot")
    elif topic_xml:
        xml, source = topic_xml, "topic"
    else:
        return None
    model = RobotModel.load(xml)
    base = base_link or root_link(model)
    tip = tip_link or default_tip(model, base)
    chain = model.chain(base, tip)
    name = robot_name(model)
    return RobotSetup(model, chain, f"{name} ({base} -> {tip})", source, name)


def _bundled(name: str, base_link: str, tip_link: str, source: str) -> RobotSetup:
    spec = robot_spec(name)
    model = RobotModel.load(robot_path(name))
    base, tip = base_link or spec.base_link, tip_link or spec.tip_link
    return RobotSetup(model, model.chain(base, tip), f"{name} ({base} -> {tip})", source, name)


def robot_name(model: RobotModel) -> str:
    """The ``<robot name=...>`` of a model's URDF (``"robot"`` if missing)."""
    from lxml import etree

    return etree.fromstring(model.urdf_xml.encode("utf-8")).get("name") or "robot"


def initial_joints(chain: Chain, values) -> np.ndarray:
    """The start configuration: ``values`` if given (checked), else mid-limits.

    Args:
        chain: the chain.
        values: ``n`` joint values [rad] or [m], or None / empty for mid-limits.

    Raises:
        ValueError: for a wrong length, NaN, or values outside the limits.
    """
    if values is None or len(values) == 0:
        return chain.mid.copy()
    q = np.asarray(list(values), dtype=float)
    if q.shape != (chain.n,):
        raise ValueError(f"initial_positions: expected {chain.n} values for joints "
                         f"{list(chain.joint_names)}, got {len(q)}")
    if not all(math.isfinite(v) for v in q) or np.any(q < chain.lower) or np.any(q > chain.upper):
        raise ValueError(f"initial_positions {q.tolist()} must be finite and within the joint "
                         f"limits {chain.lower.tolist()} .. {chain.upper.tolist()}")
    return q


__all__ = ["root_link", "default_tip", "RobotSetup", "load_robot_setup", "robot_name",
           "initial_joints"]
