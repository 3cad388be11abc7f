"""The command line's inputs, shared by its subcommands: the chain of ``--robot`` or
``--urdf``, arrays from ``.npy`` or CSV files, and poses as transforms."""

from __future__ import annotations

import numpy as np


def add_robot_options(p) -> None:
    """The robot options every solving subcommand takes, which :func:`load_chain_of` reads:
    ``--urdf`` or ``--robot`` (one of them), ``--base`` and ``--tip``."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--urdf", help="URDF file")
    src.add_argument("--robot", help="bundled robot name")
    p.add_argument("--base", help="base link (default: the bundled robot's)")
    p.add_argument("--tip", help="tip link (default: the bundled robot's)")


def load_chain_of(args):
    """The chain of ``--robot`` (a bundled robot) or ``--urdf`` with ``--base``/``--tip``."""
    from ..core.robots import ROBOTS, robot_path
    from ..core.urdf import load_chain

    if args.robot is not None:
        if args.robot not in ROBOTS:
            raise ValueError(f"unknown robot {args.robot!r}; bundled: {', '.join(ROBOTS)}")
        spec = ROBOTS[args.robot]
        urdf, base, tip = robot_path(args.robot), spec.base_link, spec.tip_link
    else:
        urdf, base, tip = args.urdf, None, None
    base, tip = args.base or base, args.tip or tip
    if base is None or tip is None:
        raise ValueError("--base and --tip are required with --urdf")
    return load_chain(urdf, base, tip)


def read_array(path: str) -> np.ndarray:
    """An ``.npy`` as it is, or a CSV of numbers as ``(rows, columns)``."""
    if path.endswith(".npy"):
        return np.load(path, allow_pickle=False)
    return np.loadtxt(path, delimiter=",", ndmin=2, dtype=float)


def poses_to_transforms(poses: np.ndarray) -> np.ndarray:
    """``(k, 4, 4)`` as they are, or ``(k, 7)`` rows ``x y z qx qy qz qw`` -> ``(k, 4, 4)``.

    Raises:
        ValueError: for another shape, or a zero quaternion.
    """
    from ..core import kinematics as kin

    P = np.asarray(poses, dtype=float)
    if P.ndim == 3 and P.shape[1:] == (4, 4):
        return P
    if P.ndim != 2 or P.shape[1] != 7:
        raise ValueError(f"poses: expected (k, 4, 4) or (k, 7) rows x y z qx qy qz qw, "
                         f"got {P.shape}")
    out = np.tile(np.eye(4), (len(P), 1, 1))
    for i, row in enumerate(P):
        if np.all(np.isfinite(row)):
            out[i] = kin.make_transform(kin.quat_xyzw_to_matrix(row[3:]), row[:3])
        else:  # its row fails with "invalid target"
            out[i, :3, 3] = np.nan
    return out
