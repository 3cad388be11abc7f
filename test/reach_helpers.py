"""Shared fixtures of the reach tests: a planar 2R arm (closed-form reach and Jacobian) and
targets on circles around its base."""

import numpy as np

from blind_search_ik import chain_from_dh
from blind_search_ik.core.kinematics import make_transform, rot_z

L1, L2 = 0.3, 0.2  # link lengths [m]: the arm reaches the annulus 0.1 <= r <= 0.5


def planar_2r(lower=-np.pi, upper=np.pi, lower1=None, upper1=None):
    """The planar 2R arm (z up, both joints about z); joint 1's limits may differ."""
    rows = [{"type": "rotary", "a": a, "alpha": 0.0, "d": 0.0, "theta": 0.0,
             "lower": lo, "upper": hi}
            for a, lo, hi in ((L1, lower if lower1 is None else lower1,
                               upper if upper1 is None else upper1), (L2, lower, upper))]
    return chain_from_dh(rows)


def ring_poses(radii, count, centre=(0.0, 0.0), phase=0.1) -> np.ndarray:
    """``(len(radii) * count, 4, 4)`` positions on circles about ``centre`` (z = 0), radius
    major; orientation: about z, along the ray."""
    out = []
    for r in radii:
        for a in phase + 2 * np.pi * np.arange(count) / count:
            out.append(make_transform(rot_z(a), [centre[0] + r * np.cos(a),
                                                 centre[1] + r * np.sin(a), 0.0]))
    return np.array(out)
