"""``pose``: a link frame at a target pose (the paper's goal, eqs 12-16)."""

from __future__ import annotations

import functools

import numpy as np

from ..kinematics import rotation_angle
from .term import METRE, RADIAN, Term, frame


class PoseTerm(Term):
    """The link at ``target`` ``(4, 4)``: position and orientation errors.

    Errors: the distance [m] between the origins and the angle [rad] of the
    rotation from the link's axes onto the target's.
    """

    kind = "pose"
    parts = (("position", METRE), ("orientation", RADIAN))

    def errors(self, T_links, q):
        R, p = frame(T_links, self.index)
        target = self.fields["target"]
        pos = np.linalg.norm(p - target[:3, 3], axis=-1)
        ori = rotation_angle(np.swapaxes(R, -1, -2) @ target[:3, :3])
        return np.stack([pos, ori], -1)

    def classic(self):
        if self.link is not None and self.link != self.ctx.chain.tip_link:
            return None
        return ("pose", {"etol": float(self.tolerances[0]),
                         "orientation_tolerance": float(self.tolerances[1]),
                         "position_only": False}, self.fields["target"])

    def compiled(self):
        params = np.concatenate([[self.index], self.scales, self.fields["target"].ravel()])
        return _kernel(), params


def _pose_kernel(T, q, seed, params, out):
    """The compiled cost (numba; its helpers are bound by ``compile_term``)."""
    i = int(params[0])
    out[0] = distance(T, i, params[6], params[10], params[14])
    out[1] = relative_angle(T, i, params[3:])
    return (out[0] / params[1]) ** 2 + (out[1] / params[2]) ** 2


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import compile_term

    return compile_term(_pose_kernel, "distance", "relative_angle")
