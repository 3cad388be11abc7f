"""The solvers under test behind one interface, all in OUR joint order.

Each peer is built for one :class:`models.RobotCase`, maps joint vectors
between its own order and ours, and offers ``fk`` (checked against our chain
before any timing) and ``solve(T, seed, mode)``. A peer that cannot be
imported is reported by :func:`load_peers`, never raised.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import sys
import warnings

import numpy as np

from blind_search_ik import BlindSearchSolver, SearchConfig, Tracker

POS_TOL, ORI_TOL = 2e-5, 1e-4   # the judge's tolerances [m], [rad]
TRACIK_EPS = 1e-5               # per twist component: |dp| <= 1.7e-5 m, angle <= 1.7e-5 rad
IKPY_TOL = None                 # scipy least_squares ftol = xtol (None: scipy default 1e-8)
PIN_DAMPING, PIN_ITERS = 1e-6, 1000


class Peer:
    """Base class: ``solve`` returns ``(q or None, iterations or None)`` in our order."""

    name = "peer"

    def __init__(self, case):
        self.case, self.chain = case, case.chain

    def reset(self) -> None:
        """Forget tracking history (start of a new path)."""

    def fk(self, q) -> np.ndarray:
        """``(4, 4)`` tip pose in the base frame by the peer's own FK."""
        raise NotImplementedError

    def solve(self, T, seed, mode):
        """Solve for target ``T`` from ``seed``; ``mode`` is ``"tracking"`` or ``"far"``."""
        raise NotImplementedError


class Ours(Peer):
    """blind_search_ik: ``Tracker`` for tracking, ``BlindSearchSolver.solve`` for far targets."""

    name = "ours"
    kernel = None  # None: the SearchConfig() default

    def __init__(self, case):
        super().__init__(case)
        config = SearchConfig() if self.kernel is None else SearchConfig(kernel=self.kernel)
        self.solver = BlindSearchSolver(case.chain, config)
        self.tracker = Tracker(self.solver)

    def reset(self):
        self.tracker.reset()

    def fk(self, q):
        return self.chain.fk(q)

    def solve(self, T, seed, mode):
        r = self.tracker.solve(T, seed) if mode == "tracking" else self.solver.solve(T, seed)
        return r.q, r.iterations


class OursNumpy(Ours):
    """``Ours`` with ``SearchConfig(kernel="numpy")``: the pure-numpy path."""

    name = "ours_numpy"
    kernel = "numpy"


class TracIK(Peer):
    """TRAC-IK (pytracik), Speed mode, KDL chain order = URDF order base -> tip."""

    name = "tracik"
    timeout = 0.005  # s; set by run.py from --tracik-timeout

    def __init__(self, case):
        super().__init__(case)
        import pytracik

        self._lib = pytracik
        with _stdout_to_stderr():  # KDL prints its URDF warnings on stdout
            self._ik = pytracik.TRAC_IK(case.base, case.tip, case.urdf_text,
                                        float(self.timeout), TRACIK_EPS,
                                        pytracik.SolveType.Speed)
        n = pytracik.get_num_joints(self._ik)
        if n != self.chain.n:
            raise ValueError(f"TRAC-IK chain has {n} joints, ours has {self.chain.n}")
        # pytracik 0.0.3 reads a <safety_controller> as limits [0, 0] (example-robot-data's
        # panda): give it our chain's limits, so every peer solves under the same bounds.
        lo = np.where(np.isfinite(self.chain.lower), self.chain.lower, -1e30)
        hi = np.where(np.isfinite(self.chain.upper), self.chain.upper, 1e30)
        pytracik.set_joint_limits(self._ik, lo.tolist(), hi.tolist())
        got = np.array([pytracik.get_joint_lower_bounds(self._ik),
                        pytracik.get_joint_upper_bounds(self._ik)])
        if not np.allclose(got, [lo, hi], rtol=0, atol=1e-12):
            raise ValueError(f"TRAC-IK did not take the joint limits: {got.tolist()}")

    def fk(self, q):
        return np.asarray(self._lib.fk(self._ik, np.asarray(q, float)), float).reshape(4, 4)

    def solve(self, T, seed, mode):
        x, y, z, w = quaternion_xyzw(T[:3, :3])
        r = self._lib.ik(self._ik, np.asarray(seed, float), T[0, 3], T[1, 3], T[2, 3],
                         x, y, z, w)
        return (np.array(r[1:]) if r[0] >= 0 else None), None


class IKPy(Peer):
    """ikpy least squares, ``orientation_mode="all"``; links mapped by URDF joint name."""

    name = "ikpy"

    def __init__(self, case):
        super().__init__(case)
        import ikpy.chain

        with warnings.catch_warnings():  # "fixed link set as active": we set the mask below
            warnings.simplefilter("ignore")
            links = ikpy.chain.Chain.from_urdf_file(
                case.urdf_path, base_elements=list(case.elements),
                last_link_vector=[0, 0, 0]).links
        names = [link.name for link in links]
        missing = [j for j in self.chain.joint_names if j not in names]
        if missing:
            raise ValueError(f"ikpy chain lacks joints {missing}")
        last = names.index(self.case.elements[-2])  # the joint into the tip link
        extra = [link.name for link in links[last + 1:-1] if link.joint_type != "fixed"]
        if extra:
            raise ValueError(f"ikpy followed the URDF past the tip into joints {extra}")
        links = links[: last + 1] + links[-1:]
        self._idx = np.array([names.index(j) for j in self.chain.joint_names])
        mask = np.zeros(len(links), bool)
        mask[self._idx] = True
        self._chain = ikpy.chain.Chain(links, active_links_mask=mask)

    def _full(self, q):
        full = np.zeros(len(self._chain.links))
        full[self._idx] = q
        return full

    def fk(self, q):
        return np.asarray(self._chain.forward_kinematics(self._full(q)), float)

    def solve(self, T, seed, mode):
        full = self._chain.inverse_kinematics(T[:3, 3], T[:3, :3], orientation_mode="all",
                                              initial_position=self._full(seed), tol=IKPY_TOL)
        return np.asarray(full, float)[self._idx], None


class Pinocchio(Peer):
    """Damped least-squares CLIK on the tip frame (pinocchio's example), clamped to limits."""

    name = "pinocchio"

    def __init__(self, case):
        super().__init__(case)
        import pinocchio as pin

        self.pin = pin
        full = pin.buildModelFromXML(case.urdf_text)
        lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in self.chain.joint_names]
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        self.data = self.model.createData()
        m = self.model
        if m.nq != self.chain.n or m.nv != self.chain.n:
            raise ValueError(f"pinocchio model has nq={m.nq}, nv={m.nv}; ours n={self.chain.n}")
        self._idx = np.array([m.joints[m.getJointId(j)].idx_q for j in self.chain.joint_names])
        self.fid = m.getFrameId(case.tip)
        base = m.getFrameId(case.base)
        if self.fid >= m.nframes or base >= m.nframes:
            raise ValueError(f"pinocchio has no frame {case.tip!r} or {case.base!r}")
        pin.framesForwardKinematics(m, self.data, pin.neutral(m))
        self.oMb = self.data.oMf[base].copy()
        self.lo, self.hi = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()

    def _to_pin(self, q):
        out = np.zeros(self.model.nq)
        out[self._idx] = q
        return out

    def fk(self, q):
        self.pin.framesForwardKinematics(self.model, self.data, self._to_pin(q))
        return (self.oMb.actInv(self.data.oMf[self.fid])).homogeneous

    def solve(self, T, seed, mode):
        pin, m, d = self.pin, self.model, self.data
        oMdes = self.oMb * pin.SE3(np.asarray(T[:3, :3]), np.asarray(T[:3, 3]))
        q, eye = self._to_pin(seed), np.eye(6)
        for it in range(PIN_ITERS):
            pin.computeJointJacobians(m, d, q)  # also the joint placements (FK)
            oMf = pin.updateFramePlacement(m, d, self.fid)
            fMd = oMf.actInv(oMdes)
            if (np.linalg.norm(fMd.translation) <= POS_TOL
                    and np.linalg.norm(pin.log3(fMd.rotation)) <= ORI_TOL):
                break
            err = pin.log6(fMd).vector
            J = -pin.Jlog6(fMd.inverse()) @ pin.getFrameJacobian(m, d, self.fid, pin.LOCAL)
            v = -J.T @ np.linalg.solve(J @ J.T + PIN_DAMPING * eye, err)
            q = np.clip(pin.integrate(m, q, v), self.lo, self.hi)
        return q[self._idx], it


PEERS = {"ours": Ours, "ours_numpy": OursNumpy, "tracik": TracIK, "ikpy": IKPy,
         "pinocchio": Pinocchio}
_DISTS = {"ours": None, "ours_numpy": None, "tracik": "pytracik", "ikpy": "ikpy",
          "pinocchio": "pin"}
_MODULES = {"ours": "blind_search_ik", "ours_numpy": "blind_search_ik", "tracik": "pytracik",
            "ikpy": "ikpy.chain", "pinocchio": "pinocchio"}


def load_peers(names):
    """Import the peers' libraries.

    Returns:
        ``(peers, notes)``: ``{name: (class, version)}`` for those that import,
        and ``{name: why not}`` for the others.
    """
    peers, notes = {}, {}
    for name in names:
        if name not in PEERS:
            notes[name] = f"unknown peer; known: {', '.join(PEERS)}"
            continue
        try:
            importlib.import_module(_MODULES[name])
            dist = _DISTS[name]
            version = importlib.metadata.version(dist) if dist else "working tree"
            peers[name] = (PEERS[name], version)
        except Exception as exc:  # ImportError, or a broken shared library
            notes[name] = f"{type(exc).__name__}: {exc}"
    return peers, notes


@contextlib.contextmanager
def _stdout_to_stderr():
    """Send what C++ code writes on file descriptor 1 to descriptor 2 meanwhile."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def quaternion_xyzw(R) -> tuple:
    """Unit quaternion ``(x, y, z, w)`` of a rotation matrix (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = ((R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4)
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = (s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s)
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = ((R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s)
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = ((R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s)
    q = np.array(q, float)
    return tuple(q / np.linalg.norm(q))
