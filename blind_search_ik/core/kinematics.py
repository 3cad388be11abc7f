"""Batched joint transforms and forward kinematics, with no ROS import.

A chain is a product of *elements*: ``F_e @ J_e(v_e)`` for every moving
element ``e`` (base to tip), then a constant tail transform ``T_tail``.
``F_e`` holds every fixed joint folded in, ``J_e`` is a rotation about (or a
translation along) the unit axis ``axis_e``, and ``v_e = mult_e * q[src_e] +
offset_e`` maps the independent joint values onto the element (mimic joints
have ``mult != 1`` or ``offset != 0`` and share ``src`` with their leader).
"""

from __future__ import annotations

import numpy as np


def skew(axes: np.ndarray) -> np.ndarray:
    """Return the cross-product matrices of ``axes``.

    Args:
        axes: ``(..., 3)`` vectors.

    Returns:
        ``(..., 3, 3)`` matrices ``K`` with ``K @ v == cross(axis, v)``.
    """
    x, y, z = axes[..., 0], axes[..., 1], axes[..., 2]
    zero = np.zeros_like(x)
    return np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
         np.stack([-y, x, zero], -1)], -2)


_EYE3 = np.eye(3)


def joint_transforms(values: np.ndarray, K: np.ndarray, K2: np.ndarray,
                     axes: np.ndarray, prismatic: np.ndarray) -> np.ndarray:
    """Build the moving part ``J_e(v)`` of every element, batched.

    Args:
        values: ``(..., m)`` element values [rad] or [m].
        K: ``(m, 3, 3)`` skew matrices of the axes.
        K2: ``(m, 3, 3)`` ``K @ K``.
        axes: ``(m, 3)`` unit axes.
        prismatic: ``(m,)`` True where the element slides, or None if none does.

    Returns:
        ``(..., m, 4, 4)`` homogeneous transforms.
    """
    out = np.empty(values.shape + (4, 4))
    out[..., 3, :3] = 0.0
    out[..., 3, 3] = 1.0
    if prismatic is not None and np.any(prismatic):
        rot = np.where(prismatic, 0.0, values)
        out[..., :3, 3] = np.where(prismatic, values, 0.0)[..., None] * axes
    else:
        rot = values
        out[..., :3, 3] = 0.0
    s = np.sin(rot)[..., None, None]
    c = (1.0 - np.cos(rot))[..., None, None]
    out[..., :3, :3] = _EYE3 + s * K + c * K2
    return out


class ElementKernel:
    """``F_e @ J_e(v)`` for a fixed list of elements, with the per-element arrays
    gathered once.

    Args:
        F: ``(m, 4, 4)`` fixed transforms of all elements.
        axes: ``(m, 3)`` unit axes of all elements.
        prismatic: ``(m,)`` sliding flags of all elements.
        index: element indices, any shape ``S``; calls take values of shape
            ``(..., *S)``.
    """

    def __init__(self, F, axes, prismatic, index):
        idx = np.asarray(index, dtype=int)
        K = skew(axes)
        F, axes, prism = F[idx], axes[idx], prismatic[idx]
        K, K2 = K[idx], (K @ K)[idx]
        self.prismatic = prism
        # F @ J(v) = F + sin(v) F.[K|0] + (1 - cos(v)) F.[K^2|0] + v F.[0|axis]:
        # one matrix product of the weights with these four fixed bases.
        shape = idx.shape
        G = np.zeros(shape + (4, 4, 4))
        G[..., 0, :, :] = F
        G[..., 1, :3, :3] = F[..., :3, :3] @ K
        G[..., 2, :3, :3] = F[..., :3, :3] @ K2
        G[..., 3, :3, 3] = (F[..., :3, :3] @ axes[..., None])[..., 0]
        self._G = G.reshape(shape + (4, 16))
        self._rot = (~prism).astype(float)
        self._slide = prism.astype(float)
        self._any_prismatic = bool(np.any(prism))

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """``(..., *S)`` element values -> ``(..., *S, 4, 4)`` ``F_e @ J_e``."""
        w = np.empty(values.shape + (1, 4))
        w[..., 0, 0] = 1.0
        if self._any_prismatic:
            w[..., 0, 1] = np.sin(values) * self._rot
            w[..., 0, 2] = (1.0 - np.cos(values)) * self._rot
            w[..., 0, 3] = values * self._slide
        else:
            w[..., 0, 1] = np.sin(values)
            w[..., 0, 2] = 1.0 - np.cos(values)
            w[..., 0, 3] = 0.0
        return (w @ self._G).reshape(values.shape + (4, 4))


def ordered_product(M: np.ndarray) -> np.ndarray:
    """``M[..., 0, :, :] @ M[..., 1, :, :] @ ...`` by pairwise halving (log2(m) calls).

    Args:
        M: ``(..., m, 4, 4)`` transforms, ``m >= 1``.

    Returns:
        ``(..., 4, 4)`` their ordered product.
    """
    while M.shape[-3] > 1:
        m = M.shape[-3]
        paired = M[..., 0:m - 1:2, :, :] @ M[..., 1:m:2, :, :]
        M = np.concatenate([paired, M[..., m - 1:, :, :]], -3) if m % 2 else paired
    return M[..., 0, :, :]


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Return the angle of rotation matrices, robust near 0 and pi.

    Args:
        R: ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(...,)`` angles [rad] in ``[0, pi]``.
    """
    vee = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                    R[..., 1, 0] - R[..., 0, 1]], -1)
    trace = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    return np.arctan2(0.5 * np.linalg.norm(vee, axis=-1), 0.5 * (trace - 1.0))


def rot_z(a: float) -> np.ndarray:
    """``(3, 3)`` rotation by ``a`` [rad] about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_x(a: float) -> np.ndarray:
    """``(3, 3)`` rotation by ``a`` [rad] about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rpy_to_matrix(rpy) -> np.ndarray:
    """Return the rotation of URDF roll-pitch-yaw angles (fixed axes x, y, z).

    Args:
        rpy: ``(3,)`` roll, pitch, yaw [rad].

    Returns:
        ``(3, 3)`` ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``.
    """
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def quat_xyzw_to_matrix(quat_xyzw) -> np.ndarray:
    """Return the rotation matrix of a unit quaternion in ROS order (x, y, z, w).

    Args:
        quat_xyzw: ``(4,)`` quaternion; it is normalised here.

    Returns:
        ``(3, 3)`` rotation matrix.

    Raises:
        ValueError: if the quaternion is not finite or has zero length.
    """
    q = np.asarray(quat_xyzw, dtype=float).reshape(-1)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(f"expected a finite (4,) quaternion x y z w, got {q.tolist()}")
    norm = np.linalg.norm(q)
    if norm < 1e-12:
        raise ValueError("quaternion has zero length")
    x, y, z, w = q / norm
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_to_quat_xyzw(R: np.ndarray) -> np.ndarray:
    """Return the unit quaternion (x, y, z, w) of a rotation matrix, with w >= 0.

    Args:
        R: ``(3, 3)`` rotation matrix.

    Returns:
        ``(4,)`` quaternion in ROS order.
    """
    m = np.asarray(R, dtype=float)
    t = np.trace(m)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    q = q / np.linalg.norm(q)
    return -q if q[3] < 0 else q


def make_transform(R=None, xyz=None) -> np.ndarray:
    """Return a ``(4, 4)`` homogeneous transform from a rotation and a translation [m]."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if xyz is not None:
        T[:3, 3] = xyz
    return T


def matrix_to_rotvec(R: np.ndarray) -> np.ndarray:
    """Return the rotation vector (axis times angle [rad]) of a ``(3, 3)`` rotation."""
    angle = float(rotation_angle(R))
    vee = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        return 0.5 * vee
    if angle < np.pi - 1e-6:
        return vee * (angle / (2.0 * np.sin(angle)))
    # Near pi: the axis is the dominant column of (R + I) / 2.
    B = 0.5 * (R + np.eye(3))
    i = int(np.argmax(np.diag(B)))
    axis = B[:, i] / np.sqrt(max(B[i, i], 1e-300))
    if axis @ vee < 0:
        axis = -axis
    return axis / np.linalg.norm(axis) * angle


def rotvec_to_matrix(rotvec) -> np.ndarray:
    """Return the ``(3, 3)`` rotation of a rotation vector [rad] (Rodrigues)."""
    w = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(w)
    if angle < 1e-12:
        return np.eye(3) + skew(w)
    K = skew(w / angle)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def interpolate_pose(T_a: np.ndarray, T_b: np.ndarray, s: float) -> np.ndarray:
    """Pose a fraction ``s`` of the way from ``T_a`` to ``T_b``: lerp and slerp."""
    R_a = T_a[:3, :3]
    w = matrix_to_rotvec(R_a.T @ T_b[:3, :3])
    return make_transform(R_a @ rotvec_to_matrix(s * w), (1 - s) * T_a[:3, 3] + s * T_b[:3, 3])
