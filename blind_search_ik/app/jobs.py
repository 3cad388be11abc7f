"""The controller's records, with no ROS import: a snapshot for an IK question and a target
in progress."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.config import SearchConfig
from .robot_setup import RobotSetup


@dataclass(frozen=True)
class Snapshot:
    """The node's state for one IK question (copied under the lock).

    Attributes:
        setup: the robot, or None before one arrives.
        config: the search configuration.
        q: ``(n,)`` the current joints (measured if known, else commanded), or None.
        measured: the measured joints by name (other chains' included), or None.
    """

    setup: RobotSetup | None
    config: SearchConfig
    q: np.ndarray | None
    measured: dict | None

    @property
    def frame_joints(self) -> dict:
        """joint name -> value for frame transforms: the measured joints, the chain's at ``q``."""
        return dict(self.measured or {}, **dict(zip(self.setup.chain.joint_names,
                                                    self.q.tolist())))


@dataclass(frozen=True)
class Job:
    """A target in the base frame (None if rejected), its diagnostics fields, the caller's
    tag and the robot it was taken for (None: no robot); ``goal`` the core Goal it is solved
    for (None: the pose ``T``), ``point`` True for a target_point (``T`` its translation)."""

    T: np.ndarray | None
    info: dict
    tag: object
    setup: RobotSetup | None
    goal: object = None
    point: bool = False


__all__ = ["Snapshot", "Job"]
