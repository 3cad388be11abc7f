"""The flat parameters of the proxy clearance, read by its compiled form.

:func:`pack` lays a :class:`~.clearance.ProxyClearance` out in one flat float64
array; :func:`.compiled.clearance_of_links` reads it. Layout: ``[margin, S, SP, SO,
O]``, then per sphere ``(frame, cx, cy, cz, r)``, per sphere pair ``(ia, ib)``, per
sphere-primitive pair ``(sphere, primitive)``, per primitive ``(kind, R^-1 (9),
t^-1 (3), par (3))``, then ``G`` and per link pair (a run of sphere pairs, link a's
spheres in order, each against every sphere of link b) ``(start, end, frame_a, centre_a
(3), r_a, frame_b, centre_b (3), r_b, count_a, count_b)``: a sphere around each link's
spheres, so a link pair, or a sphere of link a, that cannot come closer than the best so
far is skipped.
"""

from __future__ import annotations

import numpy as np

HEADER = 5
GROUP = 14  # floats per link pair


def pack(proxy, chain) -> np.ndarray:
    """The flat parameters of ``proxy`` for ``chain``'s link frames (``fk_links``); kept
    on the proxy until its obstacles change (read-only: copy it to change it)."""
    cached = getattr(proxy, "_packed", None)
    if cached is not None and cached[0] is chain:
        return cached[1]
    out = _pack(proxy, chain)
    out.setflags(write=False)
    proxy._packed = (chain, out)
    return out


def _pack(proxy, chain) -> np.ndarray:
    frame, centers = proxy.link_frame_centers(chain)
    spheres = np.column_stack([frame, centers, proxy.s_radius]).reshape(-1)
    pairs = np.column_stack([proxy.ia, proxy.ib]).reshape(-1)
    so = np.column_stack([proxy.so_s, proxy.so_o]).reshape(-1)
    prims = np.column_stack([proxy.o_kind, proxy.o_inv[:, :3, :3].reshape(-1, 9),
                             proxy.o_inv[:, :3, 3], proxy.o_par]).reshape(-1)
    head = [proxy.margin, len(frame), len(proxy.ia), len(proxy.so_s), len(proxy.o_kind)]
    groups = _groups(proxy, frame, centers)
    return np.concatenate([head, spheres, pairs, so, prims, [len(groups) // GROUP],
                           groups]).astype(float)


def _bound(frame, centers, radii, members) -> list:
    """``[frame, centre (3), radius]`` of a sphere around the spheres ``members``."""
    c = centers[members].mean(0)
    r = np.max(np.linalg.norm(centers[members] - c, axis=1) + radii[members])
    return [float(frame[members[0]]), *c, float(r)]


def _groups(proxy, frame, centers) -> np.ndarray:
    """The link-pair table: one row per run of sphere pairs of one link pair."""
    out = []
    group = proxy.ss_group
    starts = np.flatnonzero(np.r_[True, group[1:] != group[:-1]]) if len(group) else []
    for start in starts:
        end = start + int(np.argmax(np.r_[group[start:] != group[start], True]))
        a, b = np.unique(proxy.ia[start:end]), np.unique(proxy.ib[start:end])
        out += [start, end] + _bound(frame, centers, proxy.s_radius, a) \
            + _bound(frame, centers, proxy.s_radius, b) + [len(a), len(b)]
    return np.array(out, dtype=float)
