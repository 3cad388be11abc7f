"""The kernel backend: numpy (the readable reference) or numba (compiled), chosen once.

A solver asks :func:`make_backend` once, when it is built; every hot loop
(FK, candidate evaluation, pose errors, the block search) then goes through
the one object it returns. Both backends compute the same numbers up to
rounding (tests compare them).
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np

from .. import kinematics as kin
from ..chain import Chain
from ..checks import target_problem
from .grid import BlockGrid
from .model_step import MAX_MODEL_STEPS, MODEL_DAMPING

_F64 = np.dtype(np.float64)


def c64(a) -> np.ndarray:
    """``a`` (an array or anything ``np.array`` takes) as a plain, writable, aligned,
    C-ordered float64 array: ``a`` itself when it is one (about 0.25 us), else a copy.

    The kernels are compiled (and cached) for that one array type; any other would
    compile a new version on the spot.
    """
    if type(a) is np.ndarray and a.dtype is _F64 and a.flags.carray:
        return a
    return np.array(a, dtype=np.float64, order="C")

KERNELS = ("numpy", "numba", "auto")
# The oldest numba the compiled kernels are tested with (scripts/core_py312.sh's suite passed
# on 0.59.1 with numpy 1.26.4, as well as on requirements.txt's pin). A distribution's older
# numba (rosdep installs Ubuntu's python3-numba) runs the numpy kernels instead, with a warning.
MIN_NUMBA = (0, 59)


def numba_problem(version: str) -> str:
    """Why numba ``version`` (``numba.__version__``) cannot run the kernels, or ``""``."""
    try:
        major_minor = tuple(int(part) for part in version.split(".")[:2])
    except ValueError:
        return f"numba {version!r}: version not understood"
    if major_minor < MIN_NUMBA:
        return (f"numba {version} is older than {'.'.join(map(str, MIN_NUMBA))}, the oldest "
                f"tested: the numpy kernels run (pip install 'numba>={MIN_NUMBA[0]}.{MIN_NUMBA[1]}')")
    return ""


@functools.lru_cache(maxsize=None)
def compiled_kernels(kernel: str):
    """The compiled kernel module for a ``SearchConfig.kernel`` value, or None.

    Args:
        kernel: ``"numpy"``, ``"numba"`` or ``"auto"``.

    Returns:
        :mod:`.fast_kernels` for ``"numba"`` and ``"auto"`` when numba
        imports, its kernels compiled or loaded from the cache (first call
        only); None otherwise: the numpy path, silently when numba is absent,
        with a RuntimeWarning when it is older than ``MIN_NUMBA``.
    """
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {KERNELS}, got {kernel!r}")
    if kernel == "numpy":
        return None
    try:
        import numba
    except ImportError:
        return None
    problem = numba_problem(numba.__version__)
    if problem:
        warnings.warn(problem, RuntimeWarning, stacklevel=2)
        return None
    from . import fast_kernels
    fast_kernels.warm_up()
    return fast_kernels


def make_backend(chain: Chain, kernel: str = "auto"):
    """The backend for ``chain``: :class:`NumbaBackend` when ``kernel`` asks for
    compiled kernels and numba imports, else :class:`NumpyBackend`."""
    fast = compiled_kernels(kernel)
    return NumpyBackend(chain) if fast is None else NumbaBackend(chain, fast)


class NumpyBackend:
    """The reference implementation: numpy calls on the chain model."""

    name = "numpy"
    kernels = None  # no compiled kernels: the solver keeps its Python loops

    def __init__(self, chain: Chain):
        self.chain = chain

    def fk_batch(self, qs: np.ndarray) -> np.ndarray:
        """``qs (B, n)`` -> ``T_base_tip (B, 4, 4)``."""
        return self.chain.fk_batch(qs)

    def evaluate(self, qs, T_target, w_pos: float, w_ang: float, paper: bool):
        """Pose error of a batch: ``(T_base_tip (B, 4, 4), total (B,))``.

        ``total = w_pos |e|^2`` (``|e|`` if ``paper``) ``+ w_ang (e_ax + e_ay)``.
        """
        T = self.chain.fk_batch(qs)
        d = T[:, :3, 3] - T_target[:3, 3]
        d2 = np.einsum("bi,bi->b", d, d)
        total = w_pos * (np.sqrt(d2) if paper else d2)
        if w_ang:  # e_ax + e_ay = 2 - x_E . x_T - y_E . y_T
            total += w_ang * (2.0 - np.einsum("bij,ij->b", T[:, :3, :2], T_target[:3, :2]))
        return T, total

    def pose_errors(self, q, T_target, T_tip=None):
        """(position error [m], orientation error [rad]) of ``q (n,)``; ``T_tip`` is
        its FK when the caller has it."""
        T = self.chain.fk(q) if T_tip is None else T_tip
        p_err = float(np.linalg.norm(T[:3, 3] - T_target[:3, 3]))
        M = T[:3, :3].T @ T_target[:3, :3]
        vee = math.hypot(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])
        return p_err, math.atan2(0.5 * vee, 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0))

    def seed_check(self, q_in, T_target):
        """The seed clamped, and how it meets the target: ``(q (n,), finite, clamped,
        rigid, position error, orientation error)``.

        ``finite`` False: ``q_in`` has a NaN or inf (nothing else computed);
        ``rigid`` False: ``checks.target_problem`` objects to ``T_target`` (the
        errors are then NaN).
        """
        if not np.isfinite(q_in).all():
            return q_in, False, False, False, math.nan, math.nan
        q = self.chain.clamp(q_in)
        clamped = bool((q != q_in).any())
        if target_problem(T_target):
            return q, True, clamped, False, math.nan, math.nan
        return (q, True, clamped, True) + self.pose_errors(q, T_target)

    def interpolate_pose(self, T_a, T_b, s: float) -> np.ndarray:
        """``(4, 4)`` pose a fraction ``s`` from ``T_a`` to ``T_b`` (lerp and slerp)."""
        return kin.interpolate_pose(T_a, T_b, s)

    def block_search(self, grid: BlockGrid, q, step, T_target, w_pos, w_ang, paper, reg,
                     model: bool):
        """The best combination of one block: see :meth:`BlockGrid.search_numpy`.

        Returns:
            ``(q_best (n,), e_best, q_model (n,) or None)``.
        """
        out = grid.search_numpy(q, step, T_target, w_pos, w_ang, paper, reg, model)
        return out if model else (out[0], out[1], None)


class NumbaBackend:
    """The compiled kernels of :mod:`.fast_kernels`, one call per FK batch or block search."""

    name = "numba"

    def __init__(self, chain: Chain, fast):
        self.chain = chain
        self.kernels = fast  # the fast_kernels module, for the compiled descent and solve
        self._arrays = fast.chain_arrays(chain)
        self._lo, self._hi = (np.array(a, dtype=np.float64) for a in (chain.lower, chain.upper))
        self._structures: dict = {}  # id(grid) -> (structure, zero posture table, grid)

    def fk_batch(self, qs: np.ndarray) -> np.ndarray:
        """``qs (B, n)`` -> ``T_base_tip (B, 4, 4)``."""
        return self.kernels.fk_batch(*self._arrays, c64(qs))

    def evaluate(self, qs, T_target, w_pos: float, w_ang: float, paper: bool):
        """As :meth:`NumpyBackend.evaluate`."""
        fk = self.kernels
        return fk.evaluate(*self._arrays, c64(qs), c64(T_target), float(w_pos),
                           float(w_ang), bool(paper))

    def pose_errors(self, q, T_target, T_tip=None):
        """As :meth:`NumpyBackend.pose_errors`."""
        fk = self.kernels
        T = fk.fk_batch(*self._arrays, c64(q[None]))[0] if T_tip is None else c64(T_tip)
        return fk.pose_errors(T, c64(T_target))

    def seed_check(self, q_in, T_target):
        """As :meth:`NumpyBackend.seed_check`, in one compiled call."""
        fk = self.kernels
        return fk.seed_check(*self._arrays, self._lo, self._hi, c64(q_in), c64(T_target))

    def interpolate_pose(self, T_a, T_b, s: float) -> np.ndarray:
        """As :meth:`NumpyBackend.interpolate_pose`, compiled (the compiled solve's own,
        so both give the same waypoints to the last bit)."""
        from .fast_solve import interpolate_pose
        return interpolate_pose(c64(T_a), c64(T_b), float(s))

    def block_search(self, grid: BlockGrid, q, step, T_target, w_pos, w_ang, paper, reg,
                     model: bool):
        """As :meth:`NumpyBackend.block_search`, in one compiled call."""
        fk = self.kernels
        st, table = self._cached(grid)
        if reg is not None:
            tv = grid.test_values(q, step)
            table = np.array([reg(v, tv[s]) for s, v in enumerate(grid.block)], dtype=float)
        q_best, e_best, q_model, ok = fk.grid_search(
            st, c64(q), c64(step), c64(T_target), float(w_pos), float(w_ang),
            bool(paper), table, bool(model), MAX_MODEL_STEPS, MODEL_DAMPING)
        return q_best, e_best, (q_model if model and ok else None)

    def block_structure(self, grid: BlockGrid):
        """The compiled kernels' :class:`~.fast_kernels.BlockStructure` of a grid."""
        return self._cached(grid)[0]

    def _cached(self, grid: BlockGrid):
        """``(BlockStructure, zero posture table (k, 3))`` of a grid, built once."""
        cached = self._structures.get(id(grid))
        if cached is None:
            def rows(plan):
                return np.array([(kind, e, max(col, 0), grid.slot_of(grid.chain.src[e]))
                                 for kind, e, col in plan], dtype=np.int64).reshape(-1, 4)

            b = grid.block
            st = self.kernels.BlockStructure(
                *self._arrays, b.astype(np.int64), np.array(self.chain.lower[b], float),
                np.array(self.chain.upper[b], float), rows(grid.pre_plan), rows(grid.suf_plan),
                grid.var_slots.astype(np.int64), len(grid.pre_vars), int(grid.first),
                int(grid.last), grid.model.index.astype(np.int64))
            # the grid is kept alive with its entry, so its id stays unique
            cached = self._structures[id(grid)] = (st, np.zeros((len(b), 3)), grid)
        return cached[0], cached[1]
