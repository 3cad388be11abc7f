"""Algorithm 1 and its extensions: the solver, the per-solve problem, the block
grids, model steps, the tracker, and the kernel backend (numpy or numba)."""

from .backend import make_backend
from .grid import BlockGrid, combination_table
from .batch import BatchResult
from .solver import BlindSearchSolver
from .tracker import Tracker

__all__ = ["BlindSearchSolver", "BatchResult", "Tracker", "BlockGrid", "combination_table",
           "make_backend"]
