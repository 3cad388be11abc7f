"""Every serial chain of 6 or more joints in example-robot-data, found from the URDF trees.

A robot's *movable tree* is its link tree with only the branches that hold a
moving joint. A serial chain is a maximal unbranched run of it: from the root or
a branch point (a link with two or more children that lead to moving joints,
e.g. a torso that carries two arms and a head) to a leaf or the next branch
point (e.g. a wrist that carries fingers). Runs with at least ``min_joints``
moving joints are returned; arms, and humanoid legs, are such runs. Nothing is
tuned per robot: :func:`find_chains` is what ``bench/sweep.py`` runs on.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

MOVING = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class SerialChain:
    """One serial chain of a URDF file.

    Attributes:
        urdf_rel: the file, relative to example-robot-data's ``robots`` dir.
        base: the chain's first link (the root or a branch point).
        tip: its last link (a leaf or the next branch point).
        joints: the moving joints ``base -> tip``, in order.
    """

    urdf_rel: str
    base: str
    tip: str
    joints: tuple

    @property
    def name(self) -> str:
        """``<file stem>:<tip>``, unique within the sweep."""
        return f"{os.path.splitext(os.path.basename(self.urdf_rel))[0]}:{self.tip}"


def _tree(urdf_text: str):
    """``(children {link: [(joint, type, child)]}, parent {child: link}, roots)``."""
    root = ET.fromstring(urdf_text)
    children, parent = {}, {}
    links = [link.attrib["name"] for link in root.findall("link")]
    for j in root.findall("joint"):
        p, c = j.find("parent").attrib["link"], j.find("child").attrib["link"]
        kind = j.attrib.get("type", "")
        if j.find("mimic") is not None:
            kind = "mimic"  # follows another joint: not a free coordinate
        children.setdefault(p, []).append((j.attrib["name"], kind, c))
        parent[c] = p
    return children, parent, [link for link in links if link not in parent]


def find_chains(urdf_text: str, urdf_rel: str, min_joints: int = 6) -> list:
    """The serial chains of ``urdf_text`` with at least ``min_joints`` moving joints."""
    children, _, roots = _tree(urdf_text)
    moving_below = {}

    def count(link):  # moving joints in the subtree of ``link``
        if link not in moving_below:
            moving_below[link] = sum((kind in MOVING) + count(c)
                                     for _, kind, c in children.get(link, ()))
        return moving_below[link]

    def live(link):  # children whose edge or subtree moves
        return [(j, k, c) for j, k, c in children.get(link, ()) if k in MOVING or count(c)]

    out = []

    def run(base, link, joints):
        # Follow the unbranched run from ``link`` (``joints`` so far) to its end.
        while True:
            nxt = live(link)
            if len(nxt) != 1:
                break
            j, kind, link = nxt[0]
            if kind in MOVING:
                joints = joints + [j]
        if len(joints) >= min_joints:
            out.append(SerialChain(urdf_rel, base, link, tuple(joints)))
        for j, kind, c in (nxt if len(nxt) > 1 else ()):
            run(link, c, [j] if kind in MOVING else [])

    for r in roots:
        run(r, r, [])
    return out


def all_chains(robots_dir: str, min_joints: int = 6):
    """Every serial chain of every URDF under ``robots_dir``, sorted by file.

    Returns:
        ``(chains, notes)``: the chains, and one note per file that does not parse.
    """
    chains, notes = [], []
    for dirpath, _, files in sorted(os.walk(robots_dir)):
        for f in sorted(files):
            if not f.endswith(".urdf"):
                continue
            path = os.path.join(dirpath, f)
            rel = os.path.relpath(path, robots_dir)
            try:
                with open(path, "r", encoding="utf-8") as fh:
                    chains += find_chains(fh.read(), rel, min_joints)
            except (ET.ParseError, KeyError, OSError) as exc:
                notes.append(f"{rel}: not parsed ({type(exc).__name__}: {exc})")
    return chains, notes
