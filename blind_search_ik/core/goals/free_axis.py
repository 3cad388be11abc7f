"""``free_axis``: a tool axis aligned with a target direction, rotation about it free.

For suction cups, drills, spray nozzles and symmetric grippers: the link origin at
the target origin, and the link's ``axis`` (a unit vector in the link frame) along
the target frame's same axis, ``target[:3, :3] @ axis``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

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
        target, (x, y, z) = self.fields["target"], self.fields["axis"]
        K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])  # K v = axis x v
        RK, RKK = target[:3, :3] @ K, target[:3, :3] @ K @ K
        # tr(R_link^T R_t Rot(axis, t)) = tr(R_link^T R_t) + A sin t + B (1 - cos t):
        # largest at t = atan2(A, -B)
        R_link = T_link[:3, :3]
        t = math.atan2(np.vdot(R_link, RK), -np.vdot(R_link, RKK))
        out = np.eye(4)
        out[:3, :3] = target[:3, :3] + math.sin(t) * RK + (1.0 - math.cos(t)) * RKK
        out[:3, 3] = target[:3, 3]
        return out

    def nearest_compiled(self):
        if self.link is not None and self.link != self.ctx.chain.tip_link:
            return None
        return _nearest(), np.concatenate([self.fields["axis"], self.fields["target"].ravel()])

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


def _free_axis_nearest(G, ew, src, el, off, lo, hi, q_in, params, q, out):
    """:meth:`FreeAxisTerm.nearest_pose` compiled (:data:`~.compiled.NEAREST_SIGNATURE`);
    ``params``: the axis ``(3,)`` and the target (row-major ``(16,)``)."""
    for j in range(q_in.shape[0]):
        if not math.isfinite(q_in[j]):
            return -2
    T = np.empty((4, 4))
    clamped = link_frame(G, ew, src, el, off, lo, hi, q_in, q, T)
    x, y, z = params[0], params[1], params[2]
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    RK, RKK = np.empty((3, 3)), np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            RK[r, c] = params[3 + 4 * r] * K[0, c] + params[4 + 4 * r] * K[1, c] + \
                params[5 + 4 * r] * K[2, c]
    a, b = 0.0, 0.0
    for r in range(3):
        for c in range(3):
            RKK[r, c] = RK[r, 0] * K[0, c] + RK[r, 1] * K[1, c] + RK[r, 2] * K[2, c]
            a += T[r, c] * RK[r, c]
            b += T[r, c] * RKK[r, c]
    t = math.atan2(a, -b)
    s, v = math.sin(t), 1.0 - math.cos(t)
    for r in range(3):
        for c in range(3):
            out[r, c] = params[3 + 4 * r + c] + s * RK[r, c] + v * RKK[r, c]
        out[r, 3] = params[3 + 4 * r + 3]
        out[3, r] = 0.0
    out[3, 3] = 1.0
    return 1 if clamped else 0


@functools.lru_cache(maxsize=None)
def _nearest():
    from .compiled import compile_nearest

    return compile_nearest(_free_axis_nearest)
