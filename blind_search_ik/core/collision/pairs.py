"""Which link pairs are checked: adjacent, always and never colliding pairs are skipped.

As MoveIt Setup Assistant: adjacent links, and pairs that over a large random sample
of configurations are always (at least ``always_fraction``) or never in collision.
The sample runs on the conservative proxies (a pair the proxies never find touching
never touches); a pair the proxies find always touching is confirmed with the exact
check on part of the sample. Where an SRDF is given, its ``<disable_collisions>``
pairs are skipped instead of the sampled ones (adjacent pairs still are).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from dataclasses import dataclass, field

import numpy as np

from .bodies import Bodies, adjacent_pairs
from .clearance import ProxyClearance
from .exact import ExactChecker

N_SAMPLES = 10_000
ALWAYS_FRACTION = 0.95
EXACT_CONFIRM = 200  # samples the exact check confirms an "always" pair on
_CACHE: dict = {}


@dataclass
class PairSelection:
    """Attributes:
        checked: ``(a, b)`` pairs to check, sorted.
        disabled: ``(a, b)`` -> reason (``adjacent``, ``always``, ``never``, ``srdf``).
    """

    checked: list = field(default_factory=list)
    disabled: dict = field(default_factory=dict)

    def reasons(self) -> dict:
        """Reason -> count of disabled pairs."""
        out: dict = {}
        for reason in self.disabled.values():
            out[reason] = out.get(reason, 0) + 1
        return out


def parse_srdf_disabled(srdf, links) -> set:
    """``<disable_collisions link1 link2/>`` pairs of an SRDF (XML text or a file path).

    Raises:
        ValueError: for malformed XML, entity declarations, or a link the URDF lacks.
    """
    from lxml import etree

    text = str(srdf)
    if "<" not in text:
        with open(text, "r", encoding="utf-8") as f:
            text = f.read()
    if "<!ENTITY" in text:
        raise ValueError("SRDF declares XML entities; they are not accepted")
    parser = etree.XMLParser(resolve_entities=False, load_dtd=False, no_network=True)
    try:
        root = etree.fromstring(text.encode("utf-8"), parser)
    except etree.XMLSyntaxError as exc:
        raise ValueError(f"malformed SRDF XML: {exc}") from exc
    known, out = set(links), set()
    for e in root.iter("disable_collisions"):
        a, b = e.get("link1"), e.get("link2")
        for attr, name in (("link1", a), ("link2", b)):
            if name not in known:
                raise ValueError(f"SRDF disable_collisions {attr}={name!r}: not a link of the "
                                 f"URDF ({', '.join(sorted(known))})")
        out.add(tuple(sorted((a, b))))
    return out


def _key(model, chain, positions, n_samples, seed, always_fraction, srdf_pairs) -> str:
    h = hashlib.sha256(model.urdf_xml.encode("utf-8"))
    h.update(json.dumps([chain.base_link, chain.tip_link, sorted(positions.items()),
                         n_samples, seed, always_fraction, sorted(srdf_pairs or [])]).encode())
    return h.hexdigest()


def select_pairs(geometry, chain, positions=None, srdf=None, n_samples: int = N_SAMPLES,
                 seed: int = 0, always_fraction: float = ALWAYS_FRACTION,
                 cache_dir: str | None = None) -> PairSelection:
    """The pairs to check for ``chain`` in ``geometry`` (a :class:`RobotGeometry`).

    Args:
        positions: joint values for joints outside the chain (default 0).
        srdf: SRDF text or path; its disabled pairs replace the sampled ones.
        n_samples: random configurations of the sample.
        seed: the sample's random seed.
        always_fraction: share of the sample above which a pair is "always".
        cache_dir: a directory for the cache files (one JSON per model hash); the
            cache is also kept in memory.
    """
    positions = dict(positions or {})
    links = sorted(geometry.shapes)
    srdf_pairs = parse_srdf_disabled(srdf, geometry.model.links) if srdf is not None else None
    key = _key(geometry.model, chain, positions, n_samples, seed, always_fraction, srdf_pairs)
    path = os.path.join(cache_dir, f"collision_pairs_{key[:32]}.json") if cache_dir else None
    if key not in _CACHE and path and os.path.isfile(path):
        with open(path, "r", encoding="utf-8") as f:
            saved = json.load(f)
        _CACHE[key] = PairSelection([tuple(p) for p in saved["checked"]],
                                    {(a, b): r for a, b, r in saved["disabled"]})
    if key not in _CACHE:
        _CACHE[key] = _select(geometry, chain, positions, links, srdf_pairs, n_samples, seed,
                              always_fraction)
        if path:
            os.makedirs(cache_dir, exist_ok=True)
            with open(path, "w", encoding="utf-8") as f:
                json.dump({"checked": _CACHE[key].checked, "disabled": [
                    [a, b, r] for (a, b), r in sorted(_CACHE[key].disabled.items())]}, f)
    found = _CACHE[key]
    return PairSelection(list(found.checked), dict(found.disabled))


def _select(geometry, chain, positions, links, srdf_pairs, n_samples, seed, fraction):
    bodies = Bodies(geometry.model, chain, links, positions)
    out = PairSelection()
    candidates = []
    adjacent = {tuple(sorted(p)) for p in adjacent_pairs(geometry.model, links)}
    for pair in itertools.combinations(links, 2):
        if pair in adjacent:
            out.disabled[pair] = "adjacent"
        elif srdf_pairs is not None and pair in srdf_pairs:
            out.disabled[pair] = "srdf"
        else:  # pairs rigid to each other come out as always or never
            candidates.append(pair)
    if srdf_pairs is not None or not candidates:
        out.checked = sorted(candidates)
        return out
    proxy = ProxyClearance(bodies, geometry.shapes, candidates)
    lo, hi = chain.finite_box()
    q = np.random.default_rng(seed).uniform(lo, hi, (n_samples, chain.n))
    hits = np.zeros(len(candidates), dtype=np.int64)
    for start in range(0, n_samples, 500):
        hits += (proxy.pair_distances(proxy.centers(q[start:start + 500])) <= 0.0).sum(0)
    exact = ExactChecker(bodies, geometry.shapes, [])
    for k, pair in enumerate(candidates):
        if hits[k] == 0:
            out.disabled[pair] = "never"
        elif hits[k] >= fraction * n_samples and _always(exact, pair, q, fraction):
            out.disabled[pair] = "always"
        else:
            out.checked.append(pair)
    out.checked.sort()
    return out


def _always(exact: ExactChecker, pair, q, fraction: float) -> bool:
    sample = q[:EXACT_CONFIRM]
    touching = sum(bool(exact.colliding_pairs(qk, [pair[0]], [pair[1]])) for qk in sample)
    return touching >= fraction * len(sample)
