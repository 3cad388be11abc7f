"""SearchConfig: every tuning value of the blind search, validated in one place."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

# name -> (lower, upper, unit, description). The node builds its ROS parameter
# descriptors from this table, so the ranges live here only.
SPEC = {
    "etol": (1e-9, 1.0, "m", "position tolerance etol: the tip must end within this distance "
             "of the target (paper: 0.02 mm)"),
    "orientation_tolerance": (1e-9, 3.2, "rad", "largest accepted angle between the tip's and "
                              "the target's axes"),
    "Kp": (0.0, 1e6, "-", "Kp, weight of the position error in e_total (eq 14)"),
    "Ka": (0.0, 1e6, "-", "Ka, weight of the axis alignment errors e_ax + e_ay (eq 15)"),
    "metric": (None, None, "-", "e_total form: 'squared' (default, Kp (|e|/reach)^2 + Ka "
               "(e_ax + e_ay)) or 'paper' (eq 16 as written, Kp |e| + Ka (e_ax + e_ay))"),
    "step_mode": (None, None, "-", "step rule: 'auto' (step from the current error and the "
                  "chain's reach) or 'paper' (delta_theta = k |e|)"),
    "k": (1e-6, 1e4, "rad/m", "paper step rule: delta_theta = k |e| (paper: 0.2 deg/mm = 3.49)"),
    "step_gain": (1e-3, 100.0, "-", "auto step rule: delta_theta = step_gain * error / reach"),
    "rotary_step": (1e-9, 3.2, "rad", "largest step for rotary joints, delta_theta "
                    "(paper: below 2 deg)"),
    "sliding_step": (1e-9, 10.0, "m", "largest step for sliding joints, delta_d"),
    "step_reduction": (0.01, 0.99, "-", "factor applied to the step when an iteration "
                       "finds nothing better (paper: halve)"),
    "cmax": (1, 100000, "-", "cmax, iterations per increment before the error flag"),
    "max_iterations": (1, 10000000, "-", "iteration budget of one solve, over all increments "
                       "and restarts"),
    "timeout": (1e-4, 3600.0, "s", "time budget of one solve (MoveIt: "
                "kinematics_solver_timeout)"),
    "max_step": (1e-6, 100.0, "m", "largest position increment toward a far target (default "
                 "100: none, one descent straight to the target, which needs fewer iterations)"),
    "max_rotation_step": (1e-6, 3.2, "rad", "largest orientation increment toward a far target "
                          "(default 3.2, above pi: none)"),
    "waypoint_tolerance": (1e-9, 1.0, "m", "position tolerance of the intermediate increments "
                           "toward a far target"),
    "restarts": (0, 100000, "-", "restarts from other seeds within the limits when stuck"),
    "random_seed": (0, 2 ** 31 - 1, "-", "seed of the restart generator (solves are "
                    "deterministic)"),
    "block_size": (1, 9, "-", "most joints searched jointly (3^block_size combinations); longer "
                   "chains are searched block by block"),
    "posture_weight": (0.0, 1e3, "-", "weight of the pull toward the preferred posture "
                       "(redundant chains)"),
    "displacement_weight": (0.0, 1e3, "-", "weight of the pull toward the seed (small joint "
                            "displacement)"),
    "pattern_moves": (None, None, "-", "extrapolate along accepted steps (pattern moves)"),
    "model_steps": (None, None, "-", "also try the minimiser of the quadratic through the "
                    "iteration's own combination errors (kept only if FK says it is better)"),
    "position_only": (None, None, "-", "solve for the tip position only (MoveIt: "
                      "position_only_ik)"),
    "kernel": (None, None, "-", "implementation of the hot loops (FK, grid search): 'numpy', "
               "'numba' (compiled, 2-3x faster solves; needs the optional numba package, else "
               "numpy) or 'auto' (numba when it imports); the same search up to rounding"),
}
CHOICES = {"metric": ("squared", "paper"), "step_mode": ("auto", "paper"),
           "kernel": ("numpy", "numba", "auto")}


# A time budget [s] no solve comes near: a solve under it is bounded by its iterations
# alone, so its result does not depend on the machine's load (the warm-up, the tests).
UNTIMED = 1e3


@dataclass(frozen=True)
class SearchConfig:
    """Tuning values of the blind search; the paper's names where it has them.

    See ``SPEC`` for each field's unit, range and meaning. Invalid values raise
    ValueError naming the field and its allowed range.
    """

    etol: float = 2e-5
    orientation_tolerance: float = 1e-4
    Kp: float = 1.0
    Ka: float = 1.0
    metric: str = "squared"
    step_mode: str = "auto"
    k: float = 3.49
    step_gain: float = 0.5
    rotary_step: float = 0.3
    sliding_step: float = 0.1
    step_reduction: float = 0.35
    cmax: int = 150
    max_iterations: int = 20000
    timeout: float = 2.0
    max_step: float = 100.0
    max_rotation_step: float = 3.2
    waypoint_tolerance: float = 1e-2
    # 100: attempts now stop at a stall and go straight to the target, about a third of
    # the iterations of the former 40 in increments, so the worst case costs about the same.
    restarts: int = 100
    random_seed: int = 0
    block_size: int = 7
    posture_weight: float = 0.0
    displacement_weight: float = 0.0
    pattern_moves: bool = True
    model_steps: bool = True
    position_only: bool = False
    kernel: str = "auto"

    def __post_init__(self):
        for f in fields(self):
            _validate(f.name, getattr(self, f.name), f.type)

    def replace(self, **changes) -> "SearchConfig":
        """Return a copy with some fields changed (validated)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"unknown SearchConfig fields {sorted(unknown)}; known: "
                             f"{', '.join(f.name for f in fields(self))}")
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return SearchConfig(**values)


def _validate(name: str, value, kind) -> None:
    lo, hi, unit, _ = SPEC[name]
    kind = {"float": float, "int": int, "bool": bool, "str": str}.get(kind, kind)
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"SearchConfig.{name} must be true or false, got {value!r}")
        return
    if kind is str:
        if value not in CHOICES[name]:
            raise ValueError(f"SearchConfig.{name} must be one of {CHOICES[name]}, got {value!r}")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"SearchConfig.{name} must be a number in [{lo}, {hi}] {unit}, "
                         f"got {value!r}")
    if kind is int and int(value) != value:
        raise ValueError(f"SearchConfig.{name} must be an integer in [{lo}, {hi}], got {value!r}")
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"SearchConfig.{name} must be in [{lo}, {hi}] {unit}, got {value!r}")
