"""Blind Search inverse kinematics (Cubero) for serial chains loaded from URDF."""

from .chain import Chain
from .robots import ROBOTS, load_robot

__all__ = ["Chain", "ROBOTS", "load_robot"]
