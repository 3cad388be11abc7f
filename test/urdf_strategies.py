"""Hypothesis strategy: random serial chains as URDF text (revolute, continuous,
prismatic, fixed and mimic joints; no floating joints, see mimic_arm.urdf)."""

from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

MOVING = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class RandomChain:
    """A generated URDF and the chain to cut from it."""

    xml: str
    base: str
    tip: str
    independent: tuple  # names of the independent joints, base to tip


def _f(x):
    return repr(float(x))


def _vec(v):
    return " ".join(_f(x) for x in v)


floats = st.floats  # all draws below are bounded and finite
# any direction on the sphere, plus (signed) coordinate axes for the special cases
unit_axes = st.one_of(
    st.tuples(floats(-1, 1), floats(-np.pi, np.pi)).map(
        lambda zt: np.array([np.sqrt(1 - zt[0] ** 2) * np.cos(zt[1]),
                             np.sqrt(1 - zt[0] ** 2) * np.sin(zt[1]), zt[0]])),
    st.sampled_from([s * e for e in np.eye(3) for s in (1.0, -1.0)]))


@st.composite
def _origin(draw):
    form = draw(st.sampled_from(["none", "xyz", "rpy", "both", "both"]))
    xyz = draw(st.tuples(*[floats(-0.3, 0.3)] * 3))
    rpy = draw(st.tuples(*[floats(-np.pi, np.pi)] * 3))
    xyz = f' xyz="{_vec(xyz)}"' if form in ("xyz", "both") else ""
    rpy = f' rpy="{_vec(rpy)}"' if form in ("rpy", "both") else ""
    return "" if form == "none" else f"<origin{xyz}{rpy}/>"


@st.composite
def _limits(draw, jtype):
    """``(limit element, nominal range)`` of an independent joint."""
    vel = f' velocity="{_f(draw(floats(0.1, 5)))}"' if draw(st.booleans()) else ""
    if jtype == "continuous":
        element = draw(st.sampled_from(["", f'<limit effort="1"{vel}/>']))
        return element, (-np.pi, np.pi)
    lo = draw(floats(-3, 2) if jtype == "revolute" else floats(-0.3, 0.1))
    hi = lo + draw(floats(0.1, 3) if jtype == "revolute" else floats(0.02, 0.4))
    return f'<limit lower="{_f(lo)}" upper="{_f(hi)}" effort="1"{vel}/>', (lo, hi)


@st.composite
def serial_chains(draw, min_independent=1, max_independent=20, max_joints=20):
    """A URDF of one serial chain ``link0 -> ... -> linkN`` and the chain base -> tip.

    Independent joints, fixed joints and mimic joints are interleaved; every
    mimic follows an earlier independent joint, and its limits are (the image
    of) a random sub-range of its leader's range that always keeps the middle
    20 % of it, so several mimics of one leader never empty its range.
    """
    n_ind = draw(st.integers(min_independent, max_independent))
    extra = draw(st.lists(st.sampled_from(["fixed", "mimic"]), max_size=max_joints - n_ind))
    kinds = draw(st.permutations(["ind"] * n_ind + extra))
    first = kinds.index("ind")
    kinds = ["fixed" if k == "mimic" and i < first else k for i, k in enumerate(kinds)]
    joints, ranges, names = [], {}, []
    for i, kind in enumerate(kinds):
        name = f"j{i}"
        jtype = "fixed" if kind == "fixed" else draw(st.sampled_from(MOVING))
        body = draw(_origin())
        if jtype != "fixed" and draw(floats(0, 1)) < 0.9:  # else default axis (x)
            body += f'<axis xyz="{_vec(draw(unit_axes))}"/>'
        if kind == "ind":
            limit, ranges[name] = draw(_limits(jtype))
            body += limit
            names.append(name)
        elif kind == "mimic":
            leader = draw(st.sampled_from(names))
            k = draw(floats(0.1, 2)) * draw(st.sampled_from([-1, 1]))
            c = draw(floats(-0.5, 0.5))
            if jtype != "continuous":
                a, b = ranges[leader]
                w = b - a
                sub = np.array([a + draw(floats(-0.3, 0.4)) * w, b - draw(floats(-0.3, 0.4)) * w])
                lo, hi = sorted(k * sub + c)
                body += f'<limit lower="{_f(lo)}" upper="{_f(hi)}" effort="1" velocity="1"/>'
            body += f'<mimic joint="{leader}" multiplier="{_f(k)}" offset="{_f(c)}"/>'
        joints.append(f'<joint name="{name}" type="{jtype}"><parent link="link{i}"/>'
                      f'<child link="link{i + 1}"/>{body}</joint>')
    links = "".join(f'<link name="link{i}"/>' for i in range(len(kinds) + 1))
    xml = f'<?xml version="1.0"?><robot name="random">{links}{"".join(joints)}</robot>'
    base = draw(st.integers(0, first))  # only fixed joints above the base
    return RandomChain(xml, f"link{base}", f"link{len(kinds)}", tuple(names))
