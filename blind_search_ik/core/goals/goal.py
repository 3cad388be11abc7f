"""``Goal``: a set of terms, bound to a chain; its errors, costs and success."""

from __future__ import annotations

import numpy as np

from .term import Context, Term


class Goal:
    """A goal: a list of terms with unique names.

    Args:
        terms: :class:`~.term.Term` objects (from :func:`~.spec.build_term`).

    Raises:
        ValueError: for an empty list, a non-term, or a repeated name.
    """

    def __init__(self, terms):
        terms = list(terms)
        if not terms:
            raise ValueError("goal: needs at least one term; kinds: see spec.KINDS")
        for t in terms:
            if not isinstance(t, Term):
                raise ValueError(f"goal: expected Term objects (spec.build_term), got "
                                 f"{type(t).__name__}")
        names = [t.name for t in terms]
        repeated = sorted({n for n in names if names.count(n) > 1}) if len(terms) > 1 else ()
        if repeated:
            raise ValueError(f"goal: term names must be unique, repeated: {repeated}; set "
                             "name= on one of them")
        self.terms = terms

    def __repr__(self) -> str:
        return f"Goal({self.terms!r})"

    @classmethod
    def of(cls, x) -> "Goal":
        """``x`` as a goal: a Goal as it is, a Term or a list of terms, or a bare
        ``(4, 4)`` pose (a pose goal on the tip)."""
        if isinstance(x, Goal):
            return x
        if isinstance(x, Term):
            return cls([x])
        if isinstance(x, (list, tuple)) and x and all(isinstance(t, Term) for t in x):
            return cls(x)
        from .spec import build_term
        return cls([build_term("pose", target=x)])

    def bind(self, chain, etol: float, orientation_tolerance: float, length: float,
             q_preferred, joint_scale) -> "BoundGoal":
        """The goal resolved against a chain and a solver's settings.

        Raises:
            ValueError: for a link that is not in the chain (listing its links) or a
                ``q_ref`` of the wrong length.
        """
        return self.bind_in(Context(chain, etol, orientation_tolerance, length, q_preferred,
                                    joint_scale))

    def bind_in(self, ctx: Context) -> "BoundGoal":
        """:meth:`bind` with the chain and settings of ``ctx`` (a solver keeps one)."""
        chain = ctx.chain
        for t in self.terms:
            q_ref = t.fields.get("q_ref")
            if q_ref is not None and np.shape(q_ref) != (chain.n,):
                raise ValueError(f"{t.name}.q_ref: expected shape ({chain.n},) for joints "
                                 f"{list(chain.joint_names)}, got {np.shape(q_ref)}")
        return BoundGoal([t.bind(ctx) for t in self.terms], chain)


class BoundGoal:
    """A goal bound to a chain: the numpy error, cost and success of configurations."""

    def __init__(self, terms, chain):
        self.terms, self.chain = terms, chain
        self.hard = [t for t in terms if t.hard]
        self.soft = [t for t in terms if not t.hard]

    def evaluate_hard(self, q: np.ndarray, seed: np.ndarray):
        """As :meth:`evaluate`, the hard terms' cost only."""
        return self.evaluate(q, seed, soft=False)

    def evaluate(self, q: np.ndarray, seed: np.ndarray, soft: bool = True):
        """``q (B, n)`` -> ``(cost (B,), hard errors (B, P), T_links (B, L, 4, 4))``.

        ``P`` is the total number of hard parts, in term order.
        """
        T = self.chain.fk_links(q)
        errs = [t.errors(T, q) for t in self.hard]
        E = np.concatenate(errs, 1) if errs else np.zeros((len(q), 0))
        cost = np.zeros(len(q))
        for t, e in zip(self.hard, errs):
            cost += np.square(e / t.scales).sum(1)
        for t in self.soft if soft else ():
            cost += t.cost(T, q, seed)
        return cost, E, T

    @property
    def tolerances(self) -> np.ndarray:
        """``(P,)`` tolerances of every hard part, in term order."""
        return np.concatenate([t.tolerances for t in self.hard] or [np.zeros(0)])

    @property
    def scales(self) -> np.ndarray:
        """``(P,)`` scales of every hard part (the length scale [m], or 1 rad)."""
        return np.concatenate([t.scales for t in self.hard] or [np.zeros(0)])

    def report(self, q: np.ndarray, seed: np.ndarray):
        """``(success, term_errors, unmet)`` at one configuration ``q (n,)``.

        ``term_errors`` maps each term name to its error (a hard term with two parts:
        ``name.position`` [m] and ``name.orientation`` [rad]; a soft term: its value);
        ``unmet`` lists ``"name (error > tolerance)"`` for each hard part not met.
        """
        T = self.chain.fk_links(q[None])
        errors, unmet = {}, []
        for t in self.terms:
            if not t.hard:
                errors[t.name] = float(t.value(T, q[None], seed[None])[0])
                continue
            e = t.errors(T, q[None])[0]
            for (suffix, unit), value, tol in zip(t.parts, e, t.tolerances):
                key = t.name if len(t.parts) == 1 else f"{t.name}.{suffix}"
                errors[key] = float(value)
                if not value <= tol:
                    unmet.append(f"{key} ({value:.3g} {unit} > {tol:.3g} {unit})")
        return not unmet, errors, unmet

    def classic(self):
        """``(T_base_target, SearchConfig changes, q_preferred or None)`` when every term
        has a form in the solver's pose kernels (a tip pose or position, plus posture
        and displacement pulls), else None."""
        forms = [t.classic() for t in self.terms]
        if any(f is None for f in forms) or [f[0] for f in forms].count("pose") != 1:
            return None
        keys = [k for f in forms for k in f[1] if k.endswith("_weight")]
        if len(keys) != len(set(keys)):
            return None  # two pulls of one kind: the kernels hold one each
        changes, T, q_pref = {}, None, None
        for kind, change, extra in forms:
            changes.update(change)
            if kind == "pose":
                T = extra
            elif extra is not None:
                q_pref = extra
        return T, changes, q_pref

    def nearest(self, T_links_seed: np.ndarray):
        """``(T_base_target, SearchConfig changes, q_preferred or None)`` for the pose
        kernels toward the nearest pose that meets the goal's one hard term
        (``Term.nearest_pose`` at the seed's link poses ``(L, 4, 4)``), when the other
        terms have kernel forms; else None. Hard terms that are only tested on answers
        (``Term.check_only``, the clearance) are left to that test: then the one other hard
        term may also be a tip pose or position (its kernel form)."""
        term = self.pose_term()
        if term is None:
            return None
        if len(self.hard) > 1 and term.classic() is not None:
            return self.given()
        return self.toward(term.nearest_pose(T_links_seed[term.index]))

    def given(self):
        """:meth:`nearest` where it needs no link frames: a tip pose or position term
        (its kernel form) beside check-only terms; else None."""
        term = self.pose_term()
        form = term.classic() if term is not None and len(self.hard) > 1 else None
        if form is None:
            return None
        changes = dict(form[1])
        changes.setdefault("orientation_tolerance", float(term.ctx.orientation_tolerance))
        return self.toward(form[2], changes)

    def pose_term(self):
        """The one hard term that is not check-only (the one a nearest pose is for), or
        None."""
        hard = [t for t in self.hard if not t.check_only]
        return hard[0] if len(hard) == 1 else None

    def toward(self, T, changes=None):
        """:meth:`nearest`'s answer for the nearest pose ``T (4, 4)`` (None: none);
        ``changes``: the kernels' settings for it (default: the term's tolerances)."""
        term = self.pose_term()
        if T is None or term is None:
            return None
        if changes is None:
            changes = {"etol": float(term.tolerances[0]), "orientation_tolerance": float(
                term.nearest_share * term.tolerances[1]), "position_only": False}
        if not self.soft:
            return T, changes, None
        forms = [t.classic() for t in self.soft]
        if any(f is None for f in forms):
            return None
        keys = [k for f in forms for k in f[1]]
        if len(keys) != len(set(keys)):
            return None
        changes = dict(changes)
        q_pref = None
        for _, change, extra in forms:
            changes.update(change)
            q_pref = extra if extra is not None else q_pref
        return T, changes, q_pref
