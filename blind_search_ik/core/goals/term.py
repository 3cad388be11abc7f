"""The base of every goal term: its errors from FK, its tolerance test or its weight.

A term sees the poses of every link frame of the chain, ``T_links: (B, L, 4, 4)``
(:meth:`Chain.fk_links`, in the order of ``chain.link_names``), and the joints
``q: (B, n)``. The search sums the terms' costs and never names a kind:

* a **hard** term has ``parts`` (an error each, in metres or radians) and a
  tolerance per part; its cost is ``sum((error / scale)^2)``, the scale being the
  chain's length scale for metres and 1 for radians; it is met when every part
  is within its tolerance;
* a **soft** term has a ``weight`` and a cost of its own; it never decides success.

Each term also has a compiled form (:meth:`Term.compiled`): an ``numba.njit``
function ``f(T_links (L, 4, 4), q (n,), seed (n,), params (k,), out (P,)) -> cost``
that writes the hard errors into ``out``; the compiled search calls it per candidate.
"""

from __future__ import annotations

import numpy as np

METRE, RADIAN = "m", "rad"
_TOLERANCE_FIELDS = {METRE: "position_tolerance", RADIAN: "orientation_tolerance"}


class Context:
    """What a term needs from the chain and the solver when it is bound.

    Attributes:
        chain: the :class:`~blind_search_ik.core.chain.Chain`.
        etol: default position tolerance [m].
        orientation_tolerance: default orientation tolerance [rad].
        length: the chain's length scale [m].
        q_preferred: ``(n,)`` the solver's preferred posture.
        joint_scale: ``(n,)`` 1 for rotary joints, ``length`` for sliding ones.
    """

    def __init__(self, chain, etol, orientation_tolerance, length, q_preferred, joint_scale):
        self.chain, self.etol, self.orientation_tolerance = chain, etol, orientation_tolerance
        self.length, self.q_preferred, self.joint_scale = length, q_preferred, joint_scale

    def link_index(self, link, field: str = "link") -> int:
        """Index of ``link`` (None: the tip) in ``chain.link_names``.

        Raises:
            ValueError: for a link that is not a link frame of the chain, listing them.
        """
        names = self.chain.link_names
        name = self.chain.tip_link if link is None else link
        if name not in names:
            raise ValueError(f"{field}: unknown link {name!r}; the chain's links are: "
                             f"{', '.join(names)}")
        return names.index(name)


class Term:
    """One term of a goal. Built by :func:`~.spec.build_term` (which validates fields).

    Attributes:
        kind: the kind name (a class attribute; one of ``spec.KINDS``).
        hard: True for a term that must be met.
        parts: ``(suffix, unit)`` of each error of a hard term.
        name: unique name within a goal (default: the kind).
        link: the link the term is on; None for the tip.
        weight: weight of a soft term.
        tolerances: ``(P,)`` tolerance of each part of a hard term, once bound.
        index: index of ``link`` in ``chain.link_names``, once bound.
    """

    kind = "term"
    hard = True
    parts: tuple = ()
    # Share of the orientation tolerance the pose kernels get toward ``nearest_pose``.
    nearest_share = 1.0
    # A hard term only tested on answers (no pose of its own, e.g. clearance): the solver
    # may run the pose kernels for the goal's other hard term first (``Goal.nearest``).
    check_only = False

    def __init__(self, name=None, link=None, weight=1.0, **fields):
        self.name = self.kind if name is None else name
        self.link, self.weight = link, float(weight)
        self.fields = fields
        self.tolerances = None
        self.index = None
        self.scales = None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} link={self.link!r}>"

    # ------------------------------------------------------------------ binding
    def bind(self, ctx: Context) -> "Term":
        """A copy of this term resolved against a chain and a solver's settings."""
        bound = object.__new__(type(self))  # copy.copy, without its dispatch
        bound.__dict__.update(self.__dict__)
        bound.index = ctx.link_index(self.link, f"{self.name}.link")
        bound.ctx = ctx
        bound.scales = np.array([ctx.length if u == METRE else 1.0 for _, u in self.parts])
        bound.tolerances = np.array(bound.default_tolerances(ctx), dtype=float)
        bound.prepare(ctx)
        return bound

    def default_tolerances(self, ctx: Context) -> list:
        """``(P,)`` tolerances: the fields' values, else the solver's etol and
        orientation tolerance."""
        out = []
        for _, unit in self.parts:
            given = self.fields.get(_TOLERANCE_FIELDS[unit])
            out.append((ctx.etol if unit == METRE else ctx.orientation_tolerance)
                       if given is None else given)
        return out

    def prepare(self, ctx: Context) -> None:
        """Precompute what the term needs once bound (overridden by terms that do)."""

    # ------------------------------------------------------------------ numpy form
    def errors(self, T_links: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``(B, P)`` the hard errors [m] or [rad] of a batch."""
        raise NotImplementedError

    def cost(self, T_links: np.ndarray, q: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """``(B,)`` the term's share of the total the search minimises."""
        return (np.square(self.errors(T_links, q) / self.scales)).sum(1)

    def value(self, T_links: np.ndarray, q: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """``(B,)`` what a soft term reports as its error (its unweighted cost)."""
        return self.cost(T_links, q, seed) / (self.weight or 1.0)

    def value_from_cost(self, cost: float):
        """What :meth:`value` reports, told from the term's cost (its compiled form's
        return); None when the cost does not tell it (a zero weight, or a term whose
        value is not its cost over its weight)."""
        return cost / self.weight if self.weight > 0 else None

    def links_read(self) -> list:
        """Indices (in ``chain.link_names``) of the link frames the term reads, once bound:
        the compiled search computes only those."""
        return [self.index]

    def met(self, errors: np.ndarray) -> bool:
        """Whether the ``(P,)`` errors of one configuration are within the tolerances."""
        return bool(np.all(errors <= self.tolerances))

    # ------------------------------------------------------------------ fast paths
    def classic(self):
        """The settings that make the solver's pose kernels this term, or None.

        Returns:
            ``("pose", {SearchConfig changes}, T_base_target)`` for a tip pose or
            position; ``("soft", {SearchConfig changes}, q_preferred or None)`` for
            posture and displacement; None when the term has no such form.
        """
        return None

    def nearest_pose(self, T_link: np.ndarray):
        """A pose of the link that meets this term exactly, near ``T_link (4, 4)``, or None.

        A term whose zero-error set is a family of poses (a free rotation, a box of
        bounds) returns the one nearest the link's pose at the seed; the solver then
        runs its pose kernels toward it first, and the term's own test decides.
        """
        return None

    def free_rotation(self):
        """``(3,)`` the unit axis, in the link frame, when the poses that meet this term
        exactly are the target turned about that axis through the link origin (and by
        nothing else); None otherwise."""
        return None

    def nearest_compiled(self):
        """:meth:`nearest_pose` compiled, at the link frame of a seed clamped into the
        limits: ``(njit function of compiled.NEAREST_SIGNATURE, params (k,))``, or None
        when the term has no nearest pose."""
        return None

    def compiled(self):
        """``(njit function, params (k,) float64)``: the term's compiled form."""
        raise NotImplementedError(f"term {self.name!r} ({self.kind}) has no compiled form")


class SoftTerm(Term):
    """A term that is weighed, never met."""

    hard = False

    def links_read(self) -> list:
        return []

    def errors(self, T_links, q):
        return np.zeros((len(q), 0))

    def met(self, errors) -> bool:
        return True


def frame(T_links: np.ndarray, index: int):
    """``(R (B, 3, 3), p (B, 3))`` of link ``index`` in a ``(B, L, 4, 4)`` batch."""
    T = T_links[:, index]
    return T[:, :3, :3], T[:, :3, 3]


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(B,)`` angle [rad] between ``(B, 3)`` vectors, robust near 0 and pi."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    cross = np.sqrt((ay * bz - az * by) ** 2 + (az * bx - ax * bz) ** 2 + (ax * by - ay * bx) ** 2)
    return np.arctan2(cross, ax * bx + ay * by + az * bz)
