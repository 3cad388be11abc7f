"""ReachStudy: solve and score every target, chunk by chunk, on local threads or a Dask
cluster, with a progress callback and a checkpoint directory to resume from."""

from __future__ import annotations

import copy
import hashlib
import os
import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..config import UNTIMED, SearchConfig
from .chunks import ChunkJob, solve_chunk, spatial_order
from .evaluators import DEFAULT_WEIGHTS, make_evaluators
from .results import FIELDS, ReachResult

CHUNK_SIZE = 256  # targets per chunk (a worker's unit of work)
STRIDE = 8  # one anchor every STRIDE targets of a chunk
SPINS = 4  # rotations about the tool axis tried for a free_axis target


def study_config(**fields) -> SearchConfig:
    """A study's default solver settings: ``SearchConfig`` with no time budget (solves end
    on their iteration budget, so answers do not depend on the machine's load) and 10
    restarts (an unreachable target costs at most that many)."""
    return SearchConfig(**dict({"timeout": UNTIMED, "restarts": 10}, **fields))


class ReachStudy:
    """Which targets a chain reaches, and how well.

    Args:
        chain: the chain (targets are in its base frame).
        config: the solver's settings (default :func:`study_config`).
        weights: ``{evaluator: weight}`` of the combined score (default: manipulability
            and joint_margin, 1 each); names from ``evaluators.EVALUATORS``.
        seed: ``(n,)`` every chunk's first seed (default: mid-limits).
        chunk_size, stride, spins: see ``CHUNK_SIZE``, ``STRIDE``, ``SPINS``.
        free_axis_goal: a ``free_axis`` target that spin 0 misses is solved as a
            ``free_axis`` goal (``core.goals``: rotation about the tool axis free), from
            its spin-0 answer, instead of at the other spins. Off by default: one goal
            solve at a target the arm cannot reach costs about 4 times the 3 other spins
            (the panda, docs/reach.md).
        clearance: a ``ClearanceSpec`` (``clearance_spec``): score the exact distance to
            collision too; its weight is 1 unless ``weights`` names ``clearance``.
    """

    def __init__(self, chain, config=None, weights=None, seed=None, chunk_size=CHUNK_SIZE,
                 stride=STRIDE, spins=SPINS, free_axis_goal=False, clearance=None):
        self.chain, self.config = chain, config or study_config()
        self.weights = dict(DEFAULT_WEIGHTS if weights is None else weights)
        if clearance is not None:
            self.weights.setdefault("clearance", 1.0)
        self.clearance = clearance
        make_evaluators(self.weights, clearance)  # raises: unknown name, bad weight
        self.seed = chain.mid if seed is None else np.asarray(seed, dtype=float)
        if self.seed.shape != (chain.n,) or not np.all(np.isfinite(self.seed)):
            raise ValueError(f"seed: expected {chain.n} finite joint values for "
                             f"{list(chain.joint_names)}, got {np.shape(seed)}")
        for name, value in (("chunk_size", chunk_size), ("stride", stride), ("spins", spins)):
            if int(value) != value or value < 1:
                raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
        self.chunk_size, self.stride, self.spins = int(chunk_size), int(stride), int(spins)
        self.free_axis_goal = bool(free_axis_goal)
        if self.free_axis_goal and not goals_available():
            raise ValueError("free_axis_goal: needs blind_search_ik.core.goals (not present)")
        self.key = hashlib.sha1(pickle.dumps((chain, self.config))).hexdigest()[:16]

    def jobs(self, targets) -> list:
        """The chunks of ``targets``: runs of ``chunk_size`` in spatial order."""
        order = spatial_order(targets.points)
        return [ChunkJob(i, rows, targets.take(rows), self.seed, self.chain, self.config,
                         self.key, self.weights, self.stride, self.spins, self.free_axis_goal,
                         self.clearance)
                for i, rows in enumerate(np.array_split(order, max(1, -(-len(order) //
                                                                       self.chunk_size))))]

    def placed(self, T_base0_base: np.ndarray) -> "ReachStudy":
        """This study with its base at ``T_base0_base`` (the obstacles, given in the
        nominal base frame, seen from the moved base); the targets are moved by the
        caller."""
        if self.clearance is None:
            return self
        other = copy.copy(self)
        other.clearance = self.clearance.moved(np.linalg.inv(T_base0_base))
        return other

    def run(self, targets, scheduler=None, workers=None, checkpoint=None, progress=None):
        """Solve and score every target.

        Args:
            targets: a ``Targets`` in the chain's base frame.
            scheduler: None (local threads), a Dask scheduler address (``"tcp://..."``)
                or a ``distributed.Client``.
            workers: local threads (default: every core); unused with a scheduler.
            checkpoint: a directory: each finished chunk is written there, and chunks
                already there (from an interrupted run of the same study) are not redone.
            progress: ``progress(done, total)`` after each chunk.

        Returns:
            A :class:`ReachResult`.
        """
        jobs, done = self.jobs(targets), {}
        stamp = _stamp(self, targets)
        if checkpoint is not None:
            os.makedirs(checkpoint, exist_ok=True)
            done = {j.index: r for j in jobs if (r := _load(checkpoint, j.index, stamp))}
        todo = [j for j in jobs if j.index not in done]

        def finished(part):
            done[part["index"]] = part
            if checkpoint is not None:
                _save(checkpoint, part, stamp)
            if progress is not None:
                progress(len(done), len(jobs))

        if scheduler is None:
            _run_local(todo, workers, finished)
        else:
            _run_dask(todo, scheduler, finished)
        return self._assemble(targets, jobs, done)

    def _assemble(self, targets, jobs, done) -> ReachResult:
        k, parts = len(targets), [done[j.index] for j in jobs]
        rows = np.concatenate([j.rows for j in jobs])
        names = [n for n in parts[0] if n not in ("index",)]
        arrays = {}
        for name in names:
            first = np.asarray(parts[0][name])
            full = np.empty((k,) + first.shape[1:], dtype=first.dtype if first.dtype.kind != "U"
                            else object)
            full[rows] = np.concatenate([np.asarray(p[name]) for p in parts])
            arrays[name] = full.astype(str) if first.dtype.kind == "U" else full
        scores = {n: arrays[n] for n in names if n not in FIELDS and n != "q"}
        reached = scores.pop("reached").astype(bool)
        scores["reached"] = reached.astype(float)
        return ReachResult(targets.T_base_target, targets.kind, targets.tool_axis,
                           tuple(self.chain.joint_names), arrays["q"], reached,
                           arrays["score"], scores, {n: arrays[n] for n in FIELDS
                                                     if n not in ("q", "score")})


def goals_available() -> bool:
    """Whether the goal terms (``blind_search_ik.core.goals``, with ``free_axis``) import."""
    try:
        from ..goals.spec import KINDS
    except ImportError:
        return False
    return "free_axis" in KINDS


def _run_local(jobs, workers, finished) -> None:
    from ..search.batch import default_threads

    workers = default_threads() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers}")
    if workers == 1 or len(jobs) <= 1:
        for job in jobs:
            finished(solve_chunk(job))
        return
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for part in pool.map(solve_chunk, jobs):  # in order: the same callbacks every run
            finished(part)


def _run_dask(jobs, scheduler, finished) -> None:
    from distributed import Client, as_completed

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        futures = client.map(solve_chunk, jobs, pure=False)
        for future in as_completed(futures):
            finished(future.result())
    finally:
        if client is not scheduler:
            client.close()


def _stamp(study: ReachStudy, targets) -> str:
    """A name of everything a chunk's answers depend on (a checkpoint of another study,
    or of other targets, is not used)."""
    h = hashlib.sha1(study.key.encode())
    for part in (targets.T_base_target, targets.tool_axis, study.seed):
        h.update(np.ascontiguousarray(part).tobytes())
    h.update(repr((targets.kind, sorted(study.weights.items()), study.chunk_size,
                   study.stride, study.spins, study.free_axis_goal,
                   study.clearance.key if study.clearance else None)).encode())
    return h.hexdigest()[:16]


def _path(directory: str, index: int) -> str:
    return os.path.join(directory, f"chunk_{index:06d}.npz")


def _save(directory: str, part: dict, stamp: str) -> None:
    tmp = _path(directory, part["index"]) + ".tmp.npz"
    np.savez(tmp, stamp=np.array(stamp), **{k: np.asarray(v) for k, v in part.items()})
    os.replace(tmp, _path(directory, part["index"]))  # a chunk file is whole or absent


def _load(directory: str, index: int, stamp: str):
    try:
        with np.load(_path(directory, index), allow_pickle=False) as z:
            if str(z["stamp"]) != stamp:
                return None
            part = {k: z[k] for k in z.files if k != "stamp"}
    except (OSError, KeyError, ValueError):
        return None
    part["index"] = int(part["index"])
    return part
