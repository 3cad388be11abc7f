"""``axis_bounds``: a box in position and per-axis rotation bounds in the target frame.

TRAC-IK's bounds twist: with ``d = R_target^T (p_link - p_target)`` and ``w`` the
rotation vector of ``R_target^T R_link`` (both in the target frame), each
component may lie anywhere within its bound (``inf``: free).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..kinematics import make_transform, matrix_to_rotvec, rotation_angle, rotvec_to_matrix
from .term import METRE, RADIAN, Term, frame


def rotvecs(M: np.ndarray) -> np.ndarray:
    """``(B, 3)`` rotation vectors [rad] of ``(B, 3, 3)`` rotations."""
    angle = rotation_angle(M)
    vee = np.stack([M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0],
                    M[:, 1, 0] - M[:, 0, 1]], -1)
    small = angle < 1e-9
    gain = np.where(small, 0.5, angle / (2.0 * np.sin(np.where(small, 1.0, angle))))
    out = vee * gain[:, None]
    for b in np.flatnonzero(angle >= np.pi - 1e-6):
        out[b] = matrix_to_rotvec(M[b])
    return out


_AXES = tuple(np.eye(3))  # the target frame's axes, as free_rotation gives them


class AxisBoundsTerm(Term):
    """Errors: the length [m] of the part of ``d`` outside ``position_bounds`` and
    the length [rad] of the part of ``w`` outside ``rotation_bounds``."""

    kind = "axis_bounds"
    parts = (("position", METRE), ("orientation", RADIAN))
    # A pose within an angle of the nearest pose has a rotation vector within up to
    # about 1.6 times that angle of its (the map's stretch below pi): half the tolerance.
    nearest_share = 0.5

    def errors(self, T_links, q):
        R, p = frame(T_links, self.index)
        target = self.fields["target"]
        Rt = target[:3, :3]
        d = (p - target[:3, 3]) @ Rt
        w = rotvecs(np.swapaxes(Rt, -1, -2) @ R)
        pos = np.linalg.norm(np.maximum(np.abs(d) - self.fields["position_bounds"], 0.0), axis=-1)
        ori = np.linalg.norm(np.maximum(np.abs(w) - self.fields["rotation_bounds"], 0.0), axis=-1)
        return np.stack([pos, ori], -1)

    def nearest_pose(self, T_link):
        """The pose whose offset and rotation vector in the target frame are those of
        ``T_link`` clipped into the bounds."""
        if self.link is not None and self.link != self.ctx.chain.tip_link:
            return None
        target = self.fields["target"]
        Rt = target[:3, :3]
        pb, rb = self.fields["position_bounds"], self.fields["rotation_bounds"]
        d = np.clip(Rt.T @ (T_link[:3, 3] - target[:3, 3]), -pb, pb)
        w = np.clip(matrix_to_rotvec(Rt.T @ T_link[:3, :3]), -rb, rb)
        if np.linalg.norm(w) > np.pi:  # outside the rotation vectors' ball: no such pose
            return None
        return target @ make_transform(rotvec_to_matrix(w), d)

    def free_rotation(self):
        """The target frame's axis ``k`` when the bounds free the rotation about ``k``
        alone (no position bounds; the other rotation bounds zero)."""
        rotation = self.fields["rotation_bounds"].tolist()  # plain floats: once per solve
        if any(b > 0 for b in self.fields["position_bounds"].tolist()) or \
                sum(b > 0 for b in rotation) != 1:
            return None
        return _AXES[[b > 0 for b in rotation].index(True)]

    def nearest_compiled(self):
        if self.link is not None and self.link != self.ctx.chain.tip_link:
            return None
        return _nearest(), self.params()

    def compiled(self):
        return _kernel(), self.params()

    def params(self) -> np.ndarray:
        """The compiled forms' parameters, once per bound term: ``(index, position scale,
        orientation scale, target (16,) row-major, position bounds (3,), rotation bounds
        (3,))``, ``inf`` bounds as 1e300 (a finite number the kernels compare against)."""
        p = self.__dict__.get("_params")
        if p is None:
            p = self._params = np.empty(25)
            p[0], p[1:3], p[3:19] = self.index, self.scales, self.fields["target"].ravel()
            p[19:22] = np.minimum(self.fields["position_bounds"], 1e300)
            p[22:25] = np.minimum(self.fields["rotation_bounds"], 1e300)
        return p


def _axis_bounds_kernel(T, q, seed, params, out):
    """The compiled cost (numba; its helpers are bound by ``compile_term``)."""
    i = int(params[0])
    tg = params[3:19]
    # R_target^T R_link: the transpose of relative_rotation's R_link^T R_target
    w = rotvec(relative_rotation(T, i, tg).T.copy())
    sp, so = 0.0, 0.0
    for c in range(3):
        d = 0.0
        for r in range(3):
            d += (T[i, r, 3] - tg[4 * r + 3]) * tg[4 * r + c]
        ep = max(abs(d) - params[19 + c], 0.0)
        eo = max(abs(w[c]) - params[22 + c], 0.0)
        sp += ep * ep
        so += eo * eo
    out[0], out[1] = math.sqrt(sp), math.sqrt(so)
    return sp / params[1] ** 2 + so / params[2] ** 2


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import compile_term

    return compile_term(_axis_bounds_kernel, "relative_rotation", "rotvec")


def _axis_bounds_nearest(G, ew, src, el, off, lo, hi, q_in, params, q, out):
    """:meth:`AxisBoundsTerm.nearest_pose` compiled (:data:`~.compiled.NEAREST_SIGNATURE`);
    ``params``: :meth:`AxisBoundsTerm.params`."""
    for j in range(q_in.shape[0]):
        if not math.isfinite(q_in[j]):
            return -2
    T = np.empty((4, 4))
    clamped = link_frame(G, ew, src, el, off, lo, hi, q_in, q, T)
    tg = params[3:19]
    d, M, R = np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    for c in range(3):
        s = 0.0
        for r in range(3):
            s += tg[4 * r + c] * (T[r, 3] - tg[4 * r + 3])
            M[r, c] = tg[r] * T[0, c] + tg[4 + r] * T[1, c] + tg[8 + r] * T[2, c]
        d[c] = min(max(s, -params[19 + c]), params[19 + c])
    w = rotvec(M)
    for c in range(3):
        w[c] = min(max(w[c], -params[22 + c]), params[22 + c])
    if math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) > math.pi:
        return -1  # outside the rotation vectors' ball: no such pose
    rodrigues(w, R)
    for r in range(3):
        for c in range(3):
            out[r, c] = tg[4 * r] * R[0, c] + tg[4 * r + 1] * R[1, c] + tg[4 * r + 2] * R[2, c]
        out[r, 3] = tg[4 * r + 3] + tg[4 * r] * d[0] + tg[4 * r + 1] * d[1] + \
            tg[4 * r + 2] * d[2]
        out[3, r] = 0.0
    out[3, 3] = 1.0
    return 1 if clamped else 0


@functools.lru_cache(maxsize=None)
def _nearest():
    from .compiled import compile_nearest

    return compile_nearest(_axis_bounds_nearest, "rotvec", "rodrigues")
