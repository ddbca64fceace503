"""Exact ranges of quadric regions, for enumerating the integer points of an ellipsoid.

The swing budget (:mod:`.swing_budget`) walks the grid points of a region
``u^T M u + 2 m.u + m0 <= 0`` slice by slice: the range of x over the region, at each x the
range of y, at each (x, y) an interval in z. These are those ranges, compiled scalar code
(one state at a time, where numpy's per-call overhead would dominate). Each is returned as
``(found, lo, hi)``: ``found`` False for an empty set.
"""

from __future__ import annotations

import math

from .argmax_scalar import jit

__all__ = ['quadratic_interval', 'x_range', 'y_range', 'ceil_at_least', 'floor_at_most']

_SLACK = 1e-9


@jit
def quadratic_interval(a, b, c):
    """``{t : a t^2 + 2 b t + c <= 0}`` for ``a >= 0`` as (found, lo, hi)."""
    if a <= 0.0:
        if b == 0.0:
            return c <= 0.0, -math.inf, math.inf
        t = -c / (2.0 * b)
        return (True, -math.inf, t) if b > 0 else (True, t, math.inf)
    disc = b * b - a * c
    if disc < 0.0:
        return False, 0.0, 0.0
    root = math.sqrt(disc)
    q = -(b + math.copysign(root, b)) if b != 0.0 else root
    r1, r2 = (q / a, c / q) if q != 0.0 else (0.0, 0.0)
    return (True, r1, r2) if r1 <= r2 else (True, r2, r1)


@jit
def ceil_at_least(v, bound):
    """``max(bound, ceil(v))`` for the integer ``bound``; ``bound`` for -inf and NaN (a
    loop from there stays within the grid)."""
    return math.ceil(v) if v > bound else bound


@jit
def floor_at_most(v, bound):
    """``min(bound, floor(v))`` for the integer ``bound``; ``bound`` for inf and NaN."""
    return math.floor(v) if v < bound else bound


@jit
def _widened(lo, hi):
    pad = _SLACK * (1.0 + abs(lo) + abs(hi)) + 1e-9
    return True, lo - pad, hi + pad


@jit
def _range_2d(A, B, C, d, e, f, s_max):
    """The range of t over ``{(t, s) : A t^2 + 2 B t s + C s^2 + 2 d t + 2 e s + f <= 0,
    0 <= s <= s_max}`` (a positive semidefinite form with A > 0), widened a little, as
    (found, lo, hi); (-inf, inf) if t is unbounded.

    At fixed s the t-interval is ``(-(B s + d) +- sqrt(D(s))) / A`` with the concave
    ``D(s) = (B s + d)^2 - A (C s^2 + 2 e s + f)``; its ends are concave and convex in s, so
    their extremes lie at the ends of the s-range or where their derivative vanishes, which
    is a quadratic equation in s.
    """
    if A <= 0.0:
        return True, -math.inf, math.inf
    alpha, beta, gamma = B * B - A * C, B * d - A * e, d * d - A * f
    found, s_lo, s_hi = quadratic_interval(-alpha, -beta, -gamma)
    if not found:
        return False, 0.0, 0.0
    s_lo, s_hi = max(s_lo, 0.0), min(s_hi, float(s_max))
    if s_lo > s_hi:
        return False, 0.0, 0.0
    # Stationary points: (alpha s + beta)^2 = B^2 D(s), i.e. alpha mu s^2 + 2 beta mu s
    # + beta^2 - B^2 gamma = 0 with mu = alpha - B^2 = -A C.
    mu = alpha - B * B
    n, r1, r2 = _roots(alpha * mu, beta * mu, beta * beta - B * B * gamma)
    lo, hi = math.inf, -math.inf
    for m, sv in enumerate((s_lo, s_hi, r1, r2)):
        if m >= 2 and (m - 2 >= n or not s_lo <= sv <= s_hi):
            continue
        root = math.sqrt(max(alpha * sv * sv + 2.0 * beta * sv + gamma, 0.0))
        centre = -(B * sv + d)
        lo = min(lo, (centre - root) / A)
        hi = max(hi, (centre + root) / A)
    return _widened(lo, hi)


@jit
def _roots(a, b, c):
    """Real roots of ``a s^2 + 2 b s + c = 0`` as (how many, r1, r2)."""
    if a == 0.0:
        return (0, 0.0, 0.0) if b == 0.0 else (1, -c / (2.0 * b), 0.0)
    disc = b * b - a * c
    if disc < 0.0:
        return 0, 0.0, 0.0
    root = math.sqrt(disc)
    return 2, (-b - root) / a, (-b + root) / a


@jit
def y_range(K, k, c0, x, z_max):
    """Range of y with some z in [0, z_max] and ``u^T K u + 2 k.u + c0 <= 0`` at this x."""
    return _range_2d(K[1, 1], K[1, 2], K[2, 2], K[0, 1] * x + k[1], K[0, 2] * x + k[2],
                     K[0, 0] * x * x + 2.0 * k[0] * x + c0, z_max)


@jit
def x_range(K, k, c0, z_max):
    """Range of x with some real y and z in [0, z_max] and ``u^T K u + 2 k.u + c0 <= 0``
    (minimizing over y first: a superset)."""
    if K[1, 1] <= 0.0:
        return True, -math.inf, math.inf
    g = 1.0 / K[1, 1]
    return _range_2d(K[0, 0] - K[0, 1] * K[0, 1] * g, K[0, 2] - K[0, 1] * K[1, 2] * g,
                     K[2, 2] - K[1, 2] * K[1, 2] * g, k[0] - K[0, 1] * k[1] * g,
                     k[2] - K[1, 2] * k[1] * g, c0 - k[1] * k[1] * g, z_max)


