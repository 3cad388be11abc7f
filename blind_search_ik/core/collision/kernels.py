"""The flat parameters of the proxy clearance, read by its compiled form.

:func:`pack` lays a :class:`~.clearance.ProxyClearance` out in one flat float64
array; :mod:`.compiled` reads it. Layout: the header ``[margin, S, NB, O, G, H, MAXS,
0]``, then per sphere ``(frame, cx, cy, cz, r)`` (its centre in its link frame), per body
(the spheres of one link, a run) ``(frame, first, end, bx, by, bz, R)`` (a sphere around
them), per primitive ``(kind, R^-1 (9), t^-1 (3), par (3))``, per link pair of two sphere
bodies ``(body a, body b)`` (every sphere of a against every sphere of b), per body and
primitive ``(body, primitive)`` (every sphere of the body against the primitive).
``MAXS`` is the largest body's sphere count.

The bounding spheres are the broad phase: a link pair, or a body and a primitive, whose
bounding distance cannot beat the closest so far (or the cutoff) is skipped whole
(:func:`.compiled.clearance_of_links`).
"""

from __future__ import annotations

import numpy as np

HEADER = 8
SPHERE, BODY, PRIMITIVE = 5, 7, 16  # floats per row


def pack(proxy, chain) -> np.ndarray:
    """The flat parameters of ``proxy`` for ``chain``'s link frames (``fk_links``); kept
    on the proxy until its obstacles change (read-only: copy it to change it)."""
    cached = getattr(proxy, "_packed", None)
    if cached is not None and cached[0] is chain:
        return cached[1]
    out, keys = _pack(proxy, chain)
    out.setflags(write=False)
    proxy._packed = (chain, out)
    proxy._packed_keys = keys
    return out


def group_keys(proxy, chain) -> list:
    """What each group of :func:`pack`'s layout checks, in its order (link pairs, then
    bodies against primitives): ``("pair", (a, b))`` for a link pair, ``("obstacle",
    (link, obstacle index))`` for a link against an obstacle."""
    pack(proxy, chain)
    return proxy._packed_keys


def _runs(proxy) -> dict:
    """body index -> ``(first, end)`` of its spheres (each body's spheres are one run)."""
    body = proxy.s_body
    if not len(body):
        return {}
    starts = np.flatnonzero(np.r_[True, body[1:] != body[:-1]])
    if len(starts) != len(np.unique(body)):
        raise ValueError("pack: each link's proxy spheres must be consecutive")
    ends = np.r_[starts[1:], len(body)]
    return {int(body[s]): (int(s), int(e)) for s, e in zip(starts, ends)}


def _bound(centers, radii) -> list:
    """``[centre (3), radius]`` of a sphere around spheres: the smaller of the one about
    their mean and the one about their box's centre."""
    best = None
    for c in (centers.mean(0), 0.5 * ((centers - radii[:, None]).min(0)
                                      + (centers + radii[:, None]).max(0))):
        r = float(np.max(np.linalg.norm(centers - c, axis=1) + radii))
        if best is None or r < best[3]:
            best = [*c.tolist(), r]
    return best


def _pack(proxy, chain) -> tuple:
    frame, centers = proxy.link_frame_centers(chain)
    radii = proxy.s_radius
    runs = _runs(proxy)
    bodies = sorted(runs)
    row = {b: i for i, b in enumerate(bodies)}
    body_rows = [[float(frame[runs[b][0]]), *runs[b]] + _bound(centers[slice(*runs[b])],
                                                               radii[slice(*runs[b])])
                 for b in bodies]
    pairs, keys = [], []
    group = proxy.ss_group
    for start in np.flatnonzero(np.r_[True, group[1:] != group[:-1]]) if len(group) else []:
        a, b = int(proxy.s_body[proxy.ia[start]]), int(proxy.s_body[proxy.ib[start]])
        pairs += [row[a], row[b]]
        keys.append(("pair", proxy.link_pairs[int(group[start])]))
    prim_rows, seen = [], {}
    for s, o, g in zip(proxy.so_s.tolist(), proxy.so_o.tolist(), proxy.so_group.tolist()):
        body = proxy.s_body[s]
        if (body, o) not in seen:
            seen[(body, o)] = len(seen)
            prim_rows += [row[body], o]
            link = proxy.bodies.links[body]
            keys.append(("pair", proxy.link_pairs[g]) if g >= 0 else
                        ("obstacle", (link, o - len(proxy._link_prims))))
    prims = np.column_stack([proxy.o_kind, proxy.o_inv[:, :3, :3].reshape(-1, 9),
                             proxy.o_inv[:, :3, 3], proxy.o_par]).reshape(-1)
    spheres = np.column_stack([frame, centers, radii]).reshape(-1)
    longest = max((e - f for f, e in runs.values()), default=0)
    head = [proxy.margin, len(frame), len(bodies), len(proxy.o_kind), len(pairs) // 2,
            len(prim_rows) // 2, longest, 0.0]
    out = np.concatenate([head, spheres, np.ravel(body_rows), prims, pairs, prim_rows])
    return out.astype(float), keys
