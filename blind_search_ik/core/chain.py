"""The frozen serial-chain model: joints, axes, fixed transforms and limits."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import kinematics as kin

ROTARY, SLIDING = "rotary", "sliding"


@dataclass(frozen=True, eq=False)
class Chain:
    """A serial chain from ``base_link`` to ``tip_link``.

    The model knows no file format: :func:`blind_search_ik.core.urdf.load_chain`
    and :func:`blind_search_ik.core.dh.chain_from_dh` build it.

    The chain has ``n`` independent joint variables (the search variables) and
    ``m >= n`` moving elements: mimic joints are elements that follow a leader.

    Attributes:
        joint_names: ``n`` URDF names of the independent joints, base to tip.
        joint_types: ``n`` entries, ``"rotary"`` or ``"sliding"``.
        lower: ``(n,)`` lower limits [rad] or [m]; ``-inf`` for continuous joints.
        upper: ``(n,)`` upper limits; ``+inf`` for continuous joints.
        velocity: ``(n,)`` velocity limits [rad/s] or [m/s]; ``inf`` if unknown.
        F: ``(m, 4, 4)`` fixed transform in front of each element.
        axes: ``(m, 3)`` unit axis of each element, in its own frame.
        prismatic: ``(m,)`` True for sliding elements.
        src: ``(m,)`` index of the joint variable that drives each element.
        mult: ``(m,)`` mimic multiplier (1 for ordinary joints).
        offset: ``(m,)`` mimic offset (0 for ordinary joints).
        T_tail: ``(4, 4)`` fixed transform from the last element to the tip.
        element_names: ``m`` URDF names of the elements (mimic joints included).
        base_link: name of the base frame.
        tip_link: name of the tip frame.
        link_names: names of the link frames a goal can name (the tip among them):
            the child link of every joint of the chain; ``(tip_link,)`` if not given.
        link_element: ``(L,)`` index of the element each link follows (-1: fixed to
            the base).
        link_offset: ``(L, 4, 4)`` fixed transform from that element to the link.
    """

    joint_names: tuple
    joint_types: tuple
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    F: np.ndarray
    axes: np.ndarray
    prismatic: np.ndarray
    src: np.ndarray
    mult: np.ndarray
    offset: np.ndarray
    T_tail: np.ndarray
    element_names: tuple
    base_link: str = "base"
    tip_link: str = "tip"
    link_names: tuple = ()
    link_element: np.ndarray = None
    link_offset: np.ndarray = None
    _kernel: kin.ElementKernel = field(init=False, repr=False)
    _plain: bool = field(init=False, repr=False)

    def __post_init__(self):
        n, m = len(self.joint_names), len(self.element_names)
        if n == 0:
            raise ValueError(f"chain {self.base_link} -> {self.tip_link} has no movable joints")
        for name, arr, shape in (("lower", self.lower, (n,)), ("upper", self.upper, (n,)),
                                 ("velocity", self.velocity, (n,)), ("F", self.F, (m, 4, 4)),
                                 ("axes", self.axes, (m, 3)), ("T_tail", self.T_tail, (4, 4))):
            if np.shape(arr) != shape:
                raise ValueError(f"Chain.{name}: expected shape {shape}, got {np.shape(arr)}")
        bad = [self.joint_names[i] for i in range(n) if not self.lower[i] <= self.upper[i]]
        if bad:
            raise ValueError(f"joint limits have lower > upper (or NaN) for joints {bad}")
        if not (np.all(np.isfinite(self.F)) and np.all(np.isfinite(self.T_tail))
                and np.all(np.isfinite(self.axes))):
            raise ValueError("chain transforms or axes contain NaN or inf")
        self._default_links(m)
        for arr in (self.lower, self.upper, self.velocity, self.F, self.axes, self.prismatic,
                    self.src, self.mult, self.offset, self.T_tail, self.link_element,
                    self.link_offset):
            arr.setflags(write=False)
        object.__setattr__(self, "_kernel", self.kernel(np.arange(m)))
        object.__setattr__(self, "_plain", bool(
            m == n and np.array_equal(self.src, np.arange(n)) and np.all(self.mult == 1.0)
            and np.all(self.offset == 0.0)))

    def _default_links(self, m: int) -> None:
        if not self.link_names:
            object.__setattr__(self, "link_names", (self.tip_link,))
            object.__setattr__(self, "link_element", np.array([m - 1]))
            object.__setattr__(self, "link_offset", self.T_tail[None].copy())
        L = len(self.link_names)
        element = np.asarray(self.link_element, dtype=np.int64)
        if element.shape != (L,) or np.shape(self.link_offset) != (L, 4, 4) or \
                np.any(element < -1) or np.any(element >= m):
            raise ValueError(f"Chain.link_element / link_offset: expected ({L},) indices in "
                             f"[-1, {m}) and ({L}, 4, 4) transforms")
        object.__setattr__(self, "link_element", element)
        object.__setattr__(self, "link_offset", np.array(self.link_offset, dtype=float))

    # ------------------------------------------------------------------ queries
    @property
    def n(self) -> int:
        """Number of independent joint variables."""
        return len(self.joint_names)

    @property
    def is_sliding(self) -> np.ndarray:
        """``(n,)`` True for sliding (prismatic) joint variables."""
        return np.array([t == SLIDING for t in self.joint_types])

    def finite_box(self) -> tuple:
        """``((n,), (n,))`` the limits with each infinite bound replaced by -pi / +pi.

        The one box used wherever an unbounded joint needs a finite range: the
        mid-limit posture and the restarts' random seeds.
        """
        return (np.where(np.isfinite(self.lower), self.lower, -np.pi),
                np.where(np.isfinite(self.upper), self.upper, np.pi))

    @property
    def mid(self) -> np.ndarray:
        """``(n,)`` mid-limit configuration (0 for unbounded joints)."""
        lo, hi = self.finite_box()
        both_inf = ~np.isfinite(self.lower) & ~np.isfinite(self.upper)
        return np.where(both_inf, 0.0, 0.5 * (lo + hi))

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """Clamp joint values to the limits; works on any ``(..., n)`` array."""
        return np.minimum(np.maximum(q, self.lower), self.upper)  # cheaper than np.clip

    def element_values(self, q: np.ndarray) -> np.ndarray:
        """Map ``(..., n)`` joint values to ``(..., m)`` element values."""
        if self._plain:
            return q
        return q[..., self.src] * self.mult + self.offset

    def link_length(self) -> float:
        """Sum [m] of the fixed offsets from the first joint to the tip."""
        lengths = np.linalg.norm(self.F[1:, :3, 3], axis=-1).sum()
        return float(lengths + np.linalg.norm(self.T_tail[:3, 3]))

    def reach(self) -> float:
        """Upper bound [m] on the distance from the first joint to the tip.

        ``inf`` when a sliding element is driven by an unbounded joint.
        """
        travel = np.maximum(np.abs(self.lower), np.abs(self.upper))[self.src]
        mult = np.abs(self.mult)
        slide = np.where(mult == 0.0, 0.0, travel * np.where(mult == 0.0, 1.0, mult))
        slide = np.where(self.prismatic, slide + np.abs(self.offset), 0.0).sum()
        return float(self.link_length() + slide)

    def length_scale(self) -> float:
        """Length scale [m] of the error metric, the step rule and the waypoint tolerances.

        The reach, or the fixed link lengths when an unbounded sliding joint
        makes the reach infinite; at least 1 mm.
        """
        reach = self.reach()
        return max(reach if np.isfinite(reach) else self.link_length(), 1e-3)

    def first_joint_origin(self) -> np.ndarray:
        """``(3,)`` origin of the first element's frame, in the base frame [m]."""
        return self.F[0, :3, 3].copy()

    # ------------------------------------------------------------------ FK
    def fk(self, q) -> np.ndarray:
        """Forward kinematics for one configuration.

        Args:
            q: ``(n,)`` joint values [rad] or [m].

        Returns:
            ``(4, 4)`` ``T_base_tip``.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ValueError(f"fk: expected q of shape ({self.n},), got {q.shape}")
        return self.fk_batch(q[None])[0]

    def fk_batch(self, q) -> np.ndarray:
        """Forward kinematics for a batch of configurations.

        Args:
            q: ``(B, n)`` joint values [rad] or [m].

        Returns:
            ``(B, 4, 4)`` ``T_base_tip``.
        """
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.n:
            raise ValueError(f"fk_batch: expected q of shape (B, {self.n}), got {q.shape}")
        return kin.ordered_product(self._kernel(self.element_values(q))) @ self.T_tail

    def fk_links(self, q) -> np.ndarray:
        """Forward kinematics of every link frame of :attr:`link_names`, batched.

        Args:
            q: ``(B, n)`` joint values [rad] or [m].

        Returns:
            ``(B, L, 4, 4)`` ``T_base_link`` in the order of :attr:`link_names`.
        """
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.n:
            raise ValueError(f"fk_links: expected q of shape (B, {self.n}), got {q.shape}")
        M = self._kernel(self.element_values(q))
        C = np.empty((q.shape[0], M.shape[1] + 1, 4, 4))
        C[:, 0] = np.eye(4)  # slot 0: the base; slot e + 1: after element e
        for e in range(M.shape[1]):
            C[:, e + 1] = C[:, e] @ M[:, e]
        return C[:, self.link_element + 1] @ self.link_offset

    def element_arrays(self) -> tuple:
        """``(G (m, 4, 16), ew (m, 4), src (m,), T_tail (4, 4))``: the elements as the
        compiled kernels take them (``G``: :class:`~.kinematics.ElementKernel`'s basis;
        ``ew``: rotary, prismatic, multiplier and offset of each element)."""
        kernel = self.kernel(np.arange(len(self.src)))
        ew = np.stack([~self.prismatic, self.prismatic, self.mult, self.offset], 1)
        return (kernel._G, np.array(ew, dtype=np.float64), np.array(self.src, dtype=np.int64),
                np.array(self.T_tail, dtype=np.float64))

    def kernel(self, elements) -> kin.ElementKernel:
        """A callable ``values (..., *S) -> F_e @ J_e (..., *S, 4, 4)`` for the
        elements ``elements`` (any index array of shape ``S``)."""
        return kin.ElementKernel(self.F, self.axes, self.prismatic, elements)
