"""The flat parameters of the proxy clearance, read by its compiled form.

:func:`pack` lays a :class:`~.clearance.ProxyClearance` out in one flat float64
array; :func:`.compiled.clearance_of_links` reads it. Layout: ``[margin, S, SP, SO,
O]``, then per sphere ``(frame, cx, cy, cz, r)``, per sphere pair ``(ia, ib)``, per
sphere-primitive pair ``(sphere, primitive)``, and per primitive ``(kind, R^-1 (9),
t^-1 (3), par (3))``.
"""

from __future__ import annotations

import numpy as np

HEADER = 5


def pack(proxy, chain) -> np.ndarray:
    """The flat parameters of ``proxy`` for ``chain``'s link frames (``fk_links``)."""
    frame, centers = proxy.link_frame_centers(chain)
    spheres = np.column_stack([frame, centers, proxy.s_radius]).reshape(-1)
    pairs = np.column_stack([proxy.ia, proxy.ib]).reshape(-1)
    so = np.column_stack([proxy.so_s, proxy.so_o]).reshape(-1)
    prims = np.column_stack([proxy.o_kind, proxy.o_inv[:, :3, :3].reshape(-1, 9),
                             proxy.o_inv[:, :3, 3], proxy.o_par]).reshape(-1)
    head = [proxy.margin, len(frame), len(proxy.ia), len(proxy.so_s), len(proxy.o_kind)]
    return np.concatenate([head, spheres, pairs, so, prims]).astype(float)
