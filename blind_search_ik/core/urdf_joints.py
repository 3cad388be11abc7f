"""The values of a URDF joint that a chain is built from: origin, axis and limits, each
checked; and :class:`URDFError`, which every URDF check raises."""

from __future__ import annotations

import numpy as np


class URDFError(ValueError):
    """The URDF cannot be used: empty, malformed, or a chain that cannot be cut."""


def joint_origin(joint) -> np.ndarray:
    """``(4, 4)`` the joint's ``<origin>`` (identity if absent)."""
    T = np.eye(4) if joint.origin is None else np.array(joint.origin, dtype=float)
    if not np.all(np.isfinite(T)):
        raise URDFError(f"joint {joint.name!r} has a NaN or inf in its <origin>")
    return T


def joint_axis(joint) -> np.ndarray:
    """``(3,)`` the joint's unit ``<axis>`` (x if absent)."""
    axis = np.array([1.0, 0.0, 0.0] if joint.axis is None else joint.axis, dtype=float)
    norm = np.linalg.norm(axis)
    if not np.isfinite(norm) or norm < 1e-9:
        raise URDFError(f"joint {joint.name!r} has an invalid axis {axis.tolist()}")
    return axis / norm


def joint_limits(joints: list):
    """``(lower (n,), upper (n,), velocity (n,))`` of independent joints [rad] or [m]
    (velocity [rad/s] or [m/s], inf if not given): the ``<limit>`` range (continuous
    joints: unbounded) narrowed by the ``<safety_controller>`` soft limits
    (:func:`soft_range`)."""
    lower, upper, vel = [], [], []
    for j in joints:
        lim = j.limit
        if j.type == "continuous":
            lo, hi = -np.inf, np.inf
        elif lim is None or lim.lower is None or lim.upper is None:
            raise URDFError(f"{j.type} joint {j.name!r} needs <limit lower= upper=>")
        else:
            lo, hi = float(lim.lower), float(lim.upper)
            if not (np.isfinite(lo) and np.isfinite(hi)):
                raise URDFError(f"{j.type} joint {j.name!r}: limits must be finite, got lower "
                                f"{lo} and upper {hi} (a joint without limits is continuous)")
        if not lo <= hi:
            raise URDFError(f"joint {j.name!r}: lower limit {lo} is above upper limit {hi}")
        lo, hi = soft_range(j, lo, hi)
        v = float(lim.velocity) if lim is not None and lim.velocity else np.inf
        if not v > 0:
            raise URDFError(f"joint {j.name!r}: velocity limit must be > 0, got {v}")
        lower.append(lo)
        upper.append(hi)
        vel.append(v)
    return np.array(lower), np.array(upper), np.array(vel)


def soft_range(joint, lo: float, hi: float):
    """``(lo, hi)`` narrowed to the joint's ``<safety_controller>`` soft limits:
    ``[max(lo, soft_lower_limit), min(hi, soft_upper_limit)]``.

    A soft limit that is not given leaves its side as it is (urdfdom reads a missing one
    as 0; here only the limits a URDF states narrow the range). ``k_position`` and
    ``k_velocity`` (how a controller brakes near a soft limit) do not change the range.
    A continuous joint with soft limits has them as its (finite) range.

    Raises:
        URDFError: for a soft limit that is NaN or infinite, or a range that the soft
            limits leave empty (naming the joint).
    """
    sc = getattr(joint, "safety_controller", None)
    if sc is None:
        return lo, hi
    soft = []
    for name in ("soft_lower_limit", "soft_upper_limit"):
        v = getattr(sc, name)
        if v is not None and not np.isfinite(float(v)):
            raise URDFError(f"joint {joint.name!r}: <safety_controller {name}=> must be "
                            f"finite, got {v}")
        soft.append(None if v is None else float(v))
    new_lo = lo if soft[0] is None else max(lo, soft[0])
    new_hi = hi if soft[1] is None else min(hi, soft[1])
    if not new_lo <= new_hi:
        raise URDFError(f"joint {joint.name!r}: its <safety_controller> soft limits "
                        f"[{soft[0]}, {soft[1]}] leave no range within its limits [{lo}, {hi}]")
    return new_lo, new_hi


def _follower_range(joint):
    """``(lo, hi)`` of a mimic joint: its ``<limit>`` (unbounded if it is continuous or
    has none) narrowed by its soft limits; not checked further (a follower's limits only
    narrow its leader's)."""
    lim = joint.limit
    if joint.type == "continuous" or lim is None or lim.lower is None or lim.upper is None:
        lo, hi = -np.inf, np.inf
    else:
        lo, hi = lim.lower, lim.upper
    return soft_range(joint, lo, hi)


def narrow_by_mimics(joints, index, lower, upper) -> None:
    """Shrink a leader's limits so that each of its mimic joints stays inside its own
    (soft limits included)."""
    for j in joints:
        if j.mimic is None:
            continue
        lo, hi = _follower_range(j)
        if lo == -np.inf and hi == np.inf:
            continue
        k = 1.0 if j.mimic.multiplier is None else float(j.mimic.multiplier)
        c = 0.0 if j.mimic.offset is None else float(j.mimic.offset)
        if k == 0.0:
            continue
        a, b = sorted(((lo - c) / k, (hi - c) / k))
        i = index[j.mimic.joint]
        lower[i], upper[i] = max(lower[i], a), min(upper[i], b)
        if not lower[i] <= upper[i]:
            raise URDFError(f"mimic joint {j.name!r}: its limits leave no valid range for "
                            f"its leader {j.mimic.joint!r}")
