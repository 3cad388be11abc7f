"""``free_axis``: a tool axis aligned with a target direction, rotation about it free.

For suction cups, drills, spray nozzles and symmetric grippers: the link origin at
the target origin, and the link's ``axis`` (a unit vector in the link frame) along
the target frame's same axis, ``target[:3, :3] @ axis``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..kinematics import make_transform, skew
from .term import METRE, RADIAN, Term, angle_between, frame


class FreeAxisTerm(Term):
    """Errors: the distance [m] between the origins and the angle [rad] between
    ``R_link @ axis`` and ``R_target @ axis``."""

    kind = "free_axis"
    parts = (("position", METRE), ("orientation", RADIAN))

    def prepare(self, ctx):
        self.direction = self.fields["target"][:3, :3] @ self.fields["axis"]

    def errors(self, T_links, q):
        R, p = frame(T_links, self.index)
        pos = np.linalg.norm(p - self.fields["target"][:3, 3], axis=-1)
        ori = angle_between(R @ self.fields["axis"], np.broadcast_to(self.direction, p.shape))
        return np.stack([pos, ori], -1)

    def nearest_pose(self, T_link):
        """The target turned about ``axis`` by the angle that brings it nearest ``T_link``."""
        if self.link is not None and self.link != self.ctx.chain.tip_link:
            return None
        target = self.fields["target"]
        N = T_link[:3, :3].T @ target[:3, :3]
        K = skew(self.fields["axis"])
        # tr(N Rot(axis, t)) = tr(N) + A sin t + B (1 - cos t): largest at t = atan2(A, -B)
        A, B = np.trace(N @ K), np.trace(N @ K @ K)
        t = math.atan2(A, -B)
        R = np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * (K @ K)
        return make_transform(target[:3, :3] @ R, target[:3, 3])

    def compiled(self):
        params = np.concatenate([[self.index], self.scales, self.fields["target"][:3, 3],
                                 self.fields["axis"], self.direction])
        return _kernel(), params


def _free_axis_kernel(T, q, seed, params, out):
    """The compiled cost (numba; its helpers are bound by ``compile_term``)."""
    i = int(params[0])
    out[0] = distance(T, i, params[3], params[4], params[5])
    out[1] = angle_to(T, i, params[6], params[7], params[8], params[9], params[10],
                      params[11])
    return (out[0] / params[1]) ** 2 + (out[1] / params[2]) ** 2


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import compile_term

    return compile_term(_free_axis_kernel, "distance", "angle_to")
