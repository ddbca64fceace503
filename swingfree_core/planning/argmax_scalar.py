"""The exact grid argmax of :mod:`swingfree_core.argmax` for one state, compiled.

Planning one trajectory is sequential: each step needs the previous one. For a single state,
numpy's per-call overhead (microseconds per array operation) dominates the tiny 3x3 algebra,
so this module runs the same algorithm as scalar code compiled by numba (the same IEEE
arithmetic in the same order as plain Python floats, without their interpreter overhead).
It must pick the same action as the vectorized version and the brute force; the tests check
both.

Arrays: ``c`` (10,), ``B`` (10, 3) the planning model's next state ``c + B a``; ``terms``
(n, 3) the value's quadratic form as rows ``(i, j, w)`` (:func:`terms_array`); ``Qu``
(3, 3) and ``u`` (3,) a quadratic in grid-index units; ``counts`` (3,) int64.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ['quadratic_from_affine', 'exact_grid_argmax_one', 'terms_array']

_RADIUS_SLACK = 1e-9
jit = numba.njit(cache=True)


def terms_array(weight_terms) -> np.ndarray:
    """A value's ``(i, j, w)`` weight terms as the (n, 3) float array the kernels take."""
    return np.array([(float(i), float(j), float(w)) for i, j, w in weight_terms]).reshape(-1, 3)


@jit
def quadratic_from_affine(c, B, terms, lower, step):
    """``Qu`` (3, 3) and ``u*`` (3,) in grid-index units for ``V(c + B a)``.

    ``terms``: the value function's quadratic form ``V(s) = sum w s_i s_j`` (both orders of
    an off-diagonal pair), ``lower``: the grid's minimum (3,), ``step``: its spacing.
    Maximizing ``V`` is minimizing ``(u - u*)^T Qu (u - u*)`` over integer grid indices ``u``.
    """
    # V(c + B a) = (c + B a)^T W (c + B a): with W B and W c row by row, H = B^T W B and
    # g = B^T W c are sums over the ten state rows.
    wb = np.zeros((10, 3))
    wc = np.zeros(10)
    for t in range(terms.shape[0]):
        a, b, w = int(terms[t, 0]), int(terms[t, 1]), terms[t, 2]
        wb[a, 0] += w * B[b, 0]
        wb[a, 1] += w * B[b, 1]
        wb[a, 2] += w * B[b, 2]
        wc[a] += w * c[b]
    h00 = h01 = h02 = h11 = h12 = h22 = g0 = g1 = g2 = 0.0
    for r in range(10):
        r0, r1, r2, cw = B[r, 0], B[r, 1], B[r, 2], wc[r]
        h00 += r0 * wb[r, 0]
        h01 += r0 * wb[r, 1]
        h02 += r0 * wb[r, 2]
        h11 += r1 * wb[r, 1]
        h12 += r1 * wb[r, 2]
        h22 += r2 * wb[r, 2]
        g0 += r0 * cw
        g1 += r1 * cw
        g2 += r2 * cw
    Q = np.empty((3, 3))
    Q[0, 0], Q[0, 1], Q[0, 2] = -h00, -h01, -h02
    Q[1, 0], Q[1, 1], Q[1, 2] = -h01, -h11, -h12
    Q[2, 0], Q[2, 1], Q[2, 2] = -h02, -h12, -h22
    a_star = solve3(Q, np.array([g0, g1, g2]))
    s2 = step * step
    Qu = Q * s2
    u = np.empty(3)
    for i in range(3):
        u[i] = (a_star[i] - lower[i]) / step
    return Qu, u


@jit
def solve3(A, b):
    """Solve the 3x3 system ``A x = b`` by Cramer's rule (A symmetric positive definite)."""
    a, b1, c1 = A[0, 0], A[0, 1], A[0, 2]
    d, e, f = A[1, 0], A[1, 1], A[1, 2]
    g, h, i = A[2, 0], A[2, 1], A[2, 2]
    det = a * (e * i - f * h) - b1 * (d * i - f * g) + c1 * (d * h - e * g)
    x0 = (b[0] * (e * i - f * h) - b1 * (b[1] * i - f * b[2]) + c1 * (b[1] * h - e * b[2]))
    x1 = (a * (b[1] * i - f * b[2]) - b[0] * (d * i - f * g) + c1 * (d * b[2] - b[1] * g))
    x2 = (a * (e * b[2] - b[1] * h) - b1 * (d * b[2] - b[1] * g) + b[0] * (d * h - e * g))
    return np.array([x0 / det, x1 / det, x2 / det])


@jit
def quadratic(Q, dx, dy, dz):
    """``d^T Q d`` for the symmetric (3, 3) ``Q``, ``d = (dx, dy, dz)``."""
    return (Q[0, 0] * dx * dx + Q[1, 1] * dy * dy + Q[2, 2] * dz * dz
            + 2.0 * (Q[0, 1] * dx * dy + Q[0, 2] * dx * dz + Q[1, 2] * dy * dz))


@jit
def _clamp(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


@jit
def _condition_on_fixed_axis(Qu, u, value, axis):
    """Fold an axis pinned at ``value`` into the other two (see ``argmax``)."""
    i, j = (1, 2) if axis == 0 else (0, 2) if axis == 1 else (0, 1)
    d = value - u[axis]
    qii, qij, qjj = Qu[i, i], Qu[i, j], Qu[j, j]
    det = qii * qjj - qij * qij
    bi, bj = Qu[i, axis] * d, Qu[j, axis] * d
    u = u.copy()
    u[i] -= (qjj * bi - qij * bj) / det
    u[j] -= (qii * bj - qij * bi) / det
    u[axis] = value
    Qu = Qu.copy()
    Qu[i, axis] = Qu[axis, i] = Qu[j, axis] = Qu[axis, j] = 0.0
    return Qu, u


@jit
def exact_grid_argmax_one(Qu, u, counts):
    """Grid indices (ix, iy, iz) minimizing ``q`` for one state; see ``argmax`` for the proof."""
    lo = np.zeros(3)
    hi = np.empty(3)
    offset = np.empty(3)
    for j in range(3):
        hi[j] = float(counts[j] - 1)
        offset[j] = Qu[j, 0] * u[0] + Qu[j, 1] * u[1] + Qu[j, 2] * u[2]
    for _ in range(3):
        for j in range(3):
            g_min = g_max = -offset[j]
            for k in range(3):
                a, b = Qu[j, k] * lo[k], Qu[j, k] * hi[k]
                g_min += a if a < b else b
                g_max += b if a < b else a
            half = 0.5 * Qu[j, j]
            if g_min > half:
                hi[j] = lo[j]
            elif g_max < -half:
                lo[j] = hi[j]
    for axis in (2, 1):
        if lo[axis] == hi[axis]:
            Qu, u = _condition_on_fixed_axis(Qu, u, lo[axis], axis)
    ux, uy, uz = u[0], u[1], u[2]
    q20, q21, q22 = Qu[2, 0], Qu[2, 1], Qu[2, 2]
    zlo, zhi = lo[2], hi[2]

    x0 = _clamp(round(ux), lo[0], hi[0])
    y0 = _clamp(round(uy), lo[1], hi[1])
    z0 = _clamp(round(uz - (q20 * (x0 - ux) + q21 * (y0 - uy)) / q22), zlo, zhi)
    r2 = quadratic(Qu, x0 - ux, y0 - uy, z0 - uz) * (1.0 + _RADIUS_SLACK) + 1e-12

    s11, s12, s22 = Qu[1, 1], Qu[1, 2], Qu[2, 2]
    det_s = s11 * s22 - s12 * s12
    det = Qu[0, 0] * det_s - Qu[0, 1] * (Qu[1, 0] * s22 - s12 * Qu[2, 0]) \
        + Qu[0, 2] * (Qu[1, 0] * Qu[2, 1] - s11 * Qu[2, 0])
    qinv_xx = det_s / det
    sinv_yy = s22 / det_s
    # Centre of the y-extent of the slice at offset dx: -dx * (S^-1 b)_y, b = Qu[1:, 0].
    slope_y = (s22 * Qu[1, 0] - s12 * Qu[2, 0]) / det_s
    half_x = math.sqrt(r2 * qinv_xx)
    x_start = int(max(math.ceil(ux - half_x), lo[0]))
    x_stop = int(min(math.floor(ux + half_x), hi[0]))
    best_q, bx, by, bz = math.inf, x0, y0, z0
    for x in range(x_start, x_stop + 1):
        dx = x - ux
        rho = r2 - dx * dx / qinv_xx
        if rho < 0.0:
            rho = 0.0
        half_y = math.sqrt(rho * sinv_yy)
        cy = uy - dx * slope_y
        y_start = int(max(math.ceil(cy - half_y), lo[1]))
        y_stop = int(min(math.floor(cy + half_y), hi[1]))
        for y in range(y_start, y_stop + 1):
            dy = y - uy
            z = _clamp(round(uz - (q20 * dx + q21 * dy) / q22), zlo, zhi)
            q = quadratic(Qu, dx, dy, z - uz)
            if q < best_q:
                best_q, bx, by, bz = q, x, y, z
    return int(bx), int(by), int(bz)
