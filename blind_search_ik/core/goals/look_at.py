"""``look_at``: an axis of a link points through a target point (a camera on an arm)."""

from __future__ import annotations

import functools

import numpy as np

from .term import RADIAN, Term, angle_between, frame


class LookAtTerm(Term):
    """Error: the angle [rad] between ``R_link @ axis`` and the ray from the link
    origin to ``point`` (0 when the origin is on the point)."""

    kind = "look_at"
    parts = (("orientation", RADIAN),)

    def errors(self, T_links, q):
        R, p = frame(T_links, self.index)
        return angle_between(R @ self.fields["axis"], self.fields["point"] - p)[:, None]

    def compiled(self):
        params = np.concatenate([[self.index], self.scales, self.fields["point"],
                                 self.fields["axis"]])
        return _kernel(), params


def _look_at_kernel(T, q, seed, params, out):
    """The compiled cost (numba; its helpers are bound by ``compile_term``)."""
    i = int(params[0])
    out[0] = angle_to(T, i, params[5], params[6], params[7], params[2] - T[i, 0, 3],
                      params[3] - T[i, 1, 3], params[4] - T[i, 2, 3])
    return (out[0] / params[1]) ** 2


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import compile_term

    return compile_term(_look_at_kernel, "angle_to")
