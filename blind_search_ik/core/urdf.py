"""URDF loading (yourdfpy) and cutting a serial chain out of the link tree."""

from __future__ import annotations

import io
import os

import numpy as np

from . import kinematics as kin
from .chain import ROTARY, SLIDING, Chain
from .text import short, short_list
from .urdf_joints import URDFError, joint_axis, joint_limits, joint_origin, narrow_by_mimics

_MOVING = {"revolute": ROTARY, "continuous": ROTARY, "prismatic": SLIDING}

# Limits of what a URDF may hold, checked before the model is built: a robot
# description comes from outside (a topic), and an oversized one must be
# refused at once, not parsed for seconds or searched forever.
MAX_URDF_CHARS = 10_000_000  # about 10 MB of XML text
MAX_LINKS = 1000             # links (and joints) in the whole URDF
MAX_CHAIN_JOINTS = 64        # movable joints in the chain that is cut out of it


def load_chain(urdf, base_link: str, tip_link: str) -> Chain:
    """Cut the chain ``base_link -> tip_link`` out of a URDF.

    Args:
        urdf: a file path, or the URDF XML text.
        base_link: the link the targets are expressed in.
        tip_link: the link that is driven to the target.

    Raises:
        URDFError: (a ValueError) for an empty or malformed URDF, an unknown
            link, a floating or planar joint in the chain, or bad limits.
    """
    return RobotModel.load(urdf).chain(base_link, tip_link)


class RobotModel:
    """A parsed URDF: the link tree, and chains cut out of it.

    Attributes:
        urdf_xml: the URDF text.
        links: names of all links.
        joints: URDF joint objects by name (yourdfpy).
    """

    def __init__(self, robot, urdf_xml: str):
        self.urdf_xml = urdf_xml
        self.links = [link.name for link in robot.links]
        self.joints = {j.name: j for j in robot.joints}
        self._parent_joint = {j.child: j for j in robot.joints}
        if not self.links:
            raise URDFError("URDF has no links")

    @classmethod
    def load(cls, urdf) -> "RobotModel":
        """Parse a URDF given as a path or as XML text.

        Raises:
            URDFError: if the text is empty or malformed, or the file is missing.
        """
        import yourdfpy
        from lxml import etree

        if urdf is None or (isinstance(urdf, str) and not urdf.strip()):
            raise URDFError("URDF is empty: give a file path or the URDF XML text")
        text = str(urdf)
        if "<" not in text:
            if not os.path.isfile(text):
                raise URDFError(f"URDF file not found: {text!r}")
            with open(text, "r", encoding="utf-8") as f:
                text = f.read()
            if not text.strip():
                raise URDFError(f"URDF file {urdf!r} is empty")
        _check_xml(text, etree)
        try:
            robot = yourdfpy.URDF.load(io.BytesIO(text.encode("utf-8")),
                                       build_scene_graph=False, load_meshes=False)
        except Exception as exc:  # yourdfpy raises many kinds for bad XML
            raise URDFError(f"malformed URDF ({type(exc).__name__}: {exc})") from exc
        return cls(robot.robot, text)

    # ------------------------------------------------------------------ tree
    def path_to_root(self, link: str) -> list:
        """Joints from ``link`` up to the root, tip first."""
        self._check_link(link)
        path, seen = [], {link}
        while link in self._parent_joint:
            joint = self._parent_joint[link]
            path.append(joint)
            link = joint.parent
            if link in seen:
                raise URDFError(f"URDF link tree has a cycle through {link!r}")
            seen.add(link)
        return path

    def _check_link(self, link: str) -> None:
        if link not in self.links:
            raise URDFError(f"unknown link {short(link)}; the URDF has links: "
                            f"{short_list(self.links)[1:-1]}")

    def joint_transform(self, joint, value: float) -> np.ndarray:
        """``(4, 4)`` parent->child transform of one URDF joint at ``value``."""
        T = joint_origin(joint)
        kind = _MOVING.get(joint.type)
        if kind is None or value == 0.0:
            return T
        axis = joint_axis(joint)
        if kind == ROTARY:
            J = kin.joint_transforms(np.array([value]), kin.skew(axis[None]),
                                     kin.skew(axis[None]) @ kin.skew(axis[None]),
                                     axis[None], np.array([False]))[0]
        else:
            J = kin.make_transform(xyz=axis * value)
        return T @ J

    def T_root_link(self, link: str, positions: dict | None = None) -> np.ndarray:
        """``(4, 4)`` transform of ``link`` in the root frame; unnamed joints are at 0."""
        positions = positions or {}
        T = np.eye(4)
        for joint in self.path_to_root(link):
            T = self.joint_transform(joint, self._value(joint, positions)) @ T
        return T

    def T_link_link(self, frame: str, link: str, positions: dict | None = None) -> np.ndarray:
        """``(4, 4)`` transform of ``link`` expressed in ``frame`` (``T_frame_link``)."""
        T_root_frame = self.T_root_link(frame, positions)
        return np.linalg.inv(T_root_frame) @ self.T_root_link(link, positions)

    def _value(self, joint, positions: dict) -> float:
        if joint.mimic is not None:  # multiplier 0 is valid: test for None, not falsiness
            k = 1.0 if joint.mimic.multiplier is None else float(joint.mimic.multiplier)
            c = 0.0 if joint.mimic.offset is None else float(joint.mimic.offset)
            return k * float(positions.get(joint.mimic.joint, 0.0)) + c
        return float(positions.get(joint.name, 0.0))

    # ------------------------------------------------------------------ chain
    def chain(self, base_link: str, tip_link: str) -> Chain:
        """Cut the serial chain ``base_link -> tip_link``, walking from the tip up.

        Raises:
            URDFError: for unknown links, a tip not below the base, a floating
                or planar joint, a mimic joint whose leader is outside the
                chain, or invalid limits, origins or axes.
        """
        self._check_link(base_link)
        self._check_link(tip_link)
        if base_link == tip_link:
            raise URDFError(f"base_link and tip_link are both {base_link!r}; they must differ")
        path = []
        for joint in self.path_to_root(tip_link):
            if joint.child == base_link:
                break
            path.append(joint)
        if not path or path[-1].parent != base_link:
            above = [j.parent for j in self.path_to_root(tip_link)]
            raise URDFError(f"tip {tip_link!r} is not below base {base_link!r}; "
                            f"the links above the tip are: {', '.join(above) or '(none)'}")
        return self._build(list(reversed(path)), base_link, tip_link)

    def _build(self, joints: list, base_link: str, tip_link: str) -> Chain:
        independent = [j for j in joints if j.type in _MOVING and j.mimic is None]
        names = [j.name for j in independent]
        index = {name: i for i, name in enumerate(names)}
        F, axes, prism, src, mult, offs, elem = [], [], [], [], [], [], []
        links, link_element, link_offset = [], [], []
        T = np.eye(4)
        for j in joints:
            if j.type in ("floating", "planar"):
                raise URDFError(f"joint {j.name!r} is {j.type}: only revolute, continuous, "
                                "prismatic, fixed and mimic joints can be in the chain")
            if j.type not in _MOVING and j.type != "fixed":
                raise URDFError(f"joint {j.name!r} has unknown type {j.type!r}")
            T = T @ joint_origin(j)
            if j.type == "fixed":
                links.append(j.child)
                link_element.append(len(F) - 1)
                link_offset.append(T.copy())
                continue
            leader, k, c = j.name, 1.0, 0.0
            if j.mimic is not None:
                leader, k, c = j.mimic.joint, j.mimic.multiplier, j.mimic.offset
                k = 1.0 if k is None else float(k)
                c = 0.0 if c is None else float(c)
                if leader not in index:
                    raise URDFError(f"mimic joint {j.name!r} follows {leader!r}, which is not an "
                                    f"independent joint of this chain ({', '.join(names)})")
            F.append(T)
            T = np.eye(4)
            axes.append(joint_axis(j))
            prism.append(j.type == "prismatic")
            src.append(index[leader])
            mult.append(k)
            offs.append(c)
            elem.append(j.name)
            links.append(j.child)
            link_element.append(len(F) - 1)
            link_offset.append(np.eye(4))
        if not names:
            raise URDFError(f"chain {base_link} -> {tip_link} has no movable joints "
                            f"(joints: {short_list(j.name for j in joints)[1:-1]})")
        if len(names) > MAX_CHAIN_JOINTS:
            raise URDFError(f"chain {short(base_link)} -> {short(tip_link)} has {len(names)} "
                            f"movable joints; at most {MAX_CHAIN_JOINTS} are accepted")
        lower, upper, vel = joint_limits(independent)
        narrow_by_mimics(joints, index, lower, upper)
        return Chain(tuple(names), tuple(_MOVING[j.type] for j in independent), lower, upper,
                     vel, np.array(F), np.array(axes), np.array(prism), np.array(src),
                     np.array(mult), np.array(offs), T, tuple(elem), base_link, tip_link,
                     tuple(links), np.array(link_element), np.array(link_offset))


def _check_xml(text: str, etree) -> None:
    """Refuse XML that is too big, not well formed, declares entities, or repeats names.

    Parsed strictly (yourdfpy alone falls back to lxml's recover mode, which hides
    broken XML), with the safe lxml settings spelled out rather than left to the
    defaults of a version: no entity resolution (so neither an entity bomb nor an
    external entity is expanded or read), no DTD loading, no network, no huge trees.
    """
    if len(text) > MAX_URDF_CHARS:
        raise URDFError(f"URDF is {len(text)} characters long; at most {MAX_URDF_CHARS} are "
                        "accepted")
    # Before parsing: libxml2 expands entities in attribute values even without entity
    # resolution, and an entity bomb takes it seconds to refuse.
    if "<!ENTITY" in text:
        raise URDFError("URDF declares XML entities (<!ENTITY ...>); entity declarations are "
                        "not accepted, nothing was expanded or read")
    parser = etree.XMLParser(resolve_entities=False, load_dtd=False, no_network=True,
                             huge_tree=False)
    try:
        root = etree.fromstring(text.encode("utf-8"), parser)
    except etree.XMLSyntaxError as exc:
        raise URDFError(f"malformed URDF XML: {exc}") from exc
    for kind in ("link", "joint"):
        names = [e.get("name") for e in root.iterchildren(kind)]
        if len(names) > MAX_LINKS:
            raise URDFError(f"URDF has {len(names)} {kind}s; at most {MAX_LINKS} are accepted")
        seen, repeated = set(), []
        for name in names:
            if name in seen and name not in repeated:
                repeated.append(name)
            seen.add(name)
        if repeated:
            raise URDFError(f"URDF has duplicate {kind} names {short_list(repeated)}")
