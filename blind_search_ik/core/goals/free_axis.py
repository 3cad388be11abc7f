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

    def errors(self, T_links, q):
        R, p = frame(T_links, self.index)
        target, axis = self.fields["target"], self.fields["axis"]
        pos = np.linalg.norm(p - target[:3, 3], axis=-1)
        ori = angle_between(R @ axis, np.broadcast_to(target[:3, :3] @ axis, p.shape))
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

    def free_rotation(self):
        return np.asarray(self.fields["axis"], dtype=float)

    def nearest_compiled(self):
        if self.link is not None and self.link != self.ctx.chain.tip_link:
            return None
        return _nearest(), self.params()

    def compiled(self):
        return _kernel(), self.params()

    def params(self) -> np.ndarray:
        """The compiled forms' parameters, once per bound term: ``(index, position scale,
        orientation scale, axis (3,), target (16,) row-major)``."""
        p = self.__dict__.get("_params")
        if p is None:
            p = self._params = np.empty(22)
            p[0], p[1:3], p[3:6] = self.index, self.scales, self.fields["axis"]
            p[6:] = self.fields["target"].ravel()
        return p


def _free_axis_kernel(T, q, seed, params, out):
    """The compiled cost (numba; its helpers are bound by ``compile_term``)."""
    i = int(params[0])
    ax, ay, az = params[3], params[4], params[5]
    out[0] = distance(T, i, params[9], params[13], params[17])
    out[1] = angle_to(T, i, ax, ay, az, params[6] * ax + params[7] * ay + params[8] * az,
                      params[10] * ax + params[11] * ay + params[12] * az,
                      params[14] * ax + params[15] * ay + params[16] * az)
    return (out[0] / params[1]) ** 2 + (out[1] / params[2]) ** 2


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import compile_term

    return compile_term(_free_axis_kernel, "distance", "angle_to")


def _free_axis_nearest(G, ew, src, el, off, lo, hi, q_in, params, q, out):
    """:meth:`FreeAxisTerm.nearest_pose` compiled (:data:`~.compiled.NEAREST_SIGNATURE`);
    ``params``: :meth:`FreeAxisTerm.params` (the axis at 3, the target at 6)."""
    for j in range(q_in.shape[0]):
        if not math.isfinite(q_in[j]):
            return -2
    T = np.empty((4, 4))
    clamped = link_frame(G, ew, src, el, off, lo, hi, q_in, q, T)
    x, y, z = params[3], params[4], params[5]
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    RK, RKK = np.empty((3, 3)), np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            RK[r, c] = params[6 + 4 * r] * K[0, c] + params[7 + 4 * r] * K[1, c] + \
                params[8 + 4 * r] * K[2, c]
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
            out[r, c] = params[6 + 4 * r + c] + s * RK[r, c] + v * RKK[r, c]
        out[r, 3] = params[9 + 4 * r]
        out[3, r] = 0.0
    out[3, 3] = 1.0
    return 1 if clamped else 0


@functools.lru_cache(maxsize=None)
def _nearest():
    from .compiled import compile_nearest

    return compile_nearest(_free_axis_nearest)
