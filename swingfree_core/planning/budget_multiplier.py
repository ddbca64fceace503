"""Multipliers for the swing budget's exact grid search (:mod:`.swing_budget`), compiled.

The constrained problem is ``min q(u)`` over grid indices ``u`` with ``C(u) <= b^2``, where
``q`` is the value loss (positive definite) and ``C`` the squared predicted swing (convex,
rank 2). Any multiplier ``lam >= 0`` and any feasible point bound the answer: every feasible
``u`` with ``q(u) <= r^2`` lies in the ellipsoid ``q + lam (C - b^2) <= r^2``. The search is
exact for every ``lam``; a good ``lam`` and a tight ``r^2`` only keep that ellipsoid small.

Two ways to get them:

* :func:`continuous_multiplier`, the common case and cheap: the exact multiplier of the
  problem over real ``u`` without the grid's box, by safeguarded Newton on
  ``C(u(lam)) = b^2`` (3x3 solves only), and the grid points around its solution.
* :func:`grid_multiplier`, where the box binds or rounding finds no feasible point:
  geometric bisection on the grid minimizers of ``q + lam C`` (the unconstrained grid solver
  again).

Held axes (the box bounds an active set holds) are a (3,) array: the bound, or NaN for a
free axis. Grid points are rows of an (n, 3) int64 array.
"""

from __future__ import annotations

import math

import numpy as np

from .argmax_scalar import exact_grid_argmax_one, jit, solve3

__all__ = ['swing_quadratic', 'continuous_multiplier', 'grid_multiplier', 'FREE']

#: Newton on the multiplier stops once the constrained point's ``C`` is within this fraction
#: of ``b^2``: the bound only needs a near-optimal multiplier.
_MULTIPLIER_RTOL = 1e-4
#: Beyond this multiple of ``trace Qu / trace K`` the budget is taken as out of reach over
#: the reals (``C`` rank 2 makes ``Qu + lam K`` ill-conditioned as ``lam`` grows).
_LAMBDA_LIMIT = 1e6
#: No axis held.
FREE = np.full(3, np.nan)


@jit
def swing_quadratic(K, k, k0, x, y, z):
    """``C(u) = u^T K u + 2 k.u + k0`` at ``u = (x, y, z)``."""
    return (K[0, 0] * x * x + K[1, 1] * y * y + K[2, 2] * z * z
            + 2.0 * (K[0, 1] * x * y + K[0, 2] * x * z + K[1, 2] * y * z
                     + k[0] * x + k[1] * y + k[2] * z) + k0)


@jit
def _lambda_scale(Qu, K):
    """``trace Qu / trace K``: the multiplier at which the two quadratics weigh alike."""
    return (Qu[0, 0] + Qu[1, 1] + Qu[2, 2]) / (K[0, 0] + K[1, 1] + K[2, 2])


@jit
def _lagrangian_point(Qu, u, K, k, lam, fixed):
    """The real minimizer of ``q + lam C``, ``(Qu + lam K) p = Qu u - lam k``, with the held
    axes at their bounds. Returns the system's matrix (held rows replaced by unit rows) and
    ``p``."""
    M = np.empty((3, 3))
    rhs = np.empty(3)
    for i in range(3):
        for j in range(3):
            M[i, j] = Qu[i, j] + lam * K[i, j]
        rhs[i] = Qu[i, 0] * u[0] + Qu[i, 1] * u[1] + Qu[i, 2] * u[2] - lam * k[i]
    for i in range(3):
        if not math.isnan(fixed[i]):
            for j in range(3):
                M[i, j] = 1.0 if j == i else 0.0
            rhs[i] = fixed[i]
        else:
            for j in range(3):
                if not math.isnan(fixed[j]):
                    rhs[i] -= M[i, j] * fixed[j]
                    M[i, j] = 0.0
    return M, solve3(M, rhs)


@jit
def continuous_multiplier(Qu, u, K, k, k0, b2, counts, warm_lam, warm_fixed):
    """``(found, lam, points, box_lin, box_const, held)``: the multiplier of the problem over
    real ``u`` in the grid's box, grid points near its solution (the roundings of the points
    on the multiplier's path from ``lam`` to ``8 lam``, deeper inside the budget), the box's
    multiplier terms (:func:`_box_terms`) and the axes held at the end, the warm start for
    the next state; ``found`` is False where it cannot help (the budget is infeasible even
    over the reals, or no active set is found in five rounds).

    The box is handled by an active set: the axis whose solution leaves the box furthest is
    held at the bound it crossed, an axis whose bound pulls the wrong way (its KKT
    multiplier is negative) is released, and the multiplier is solved again on that face.
    ``warm_lam`` and ``warm_fixed``, the previous state's (NaN: none), are where both start.
    """
    none = (False, 0.0, np.zeros((0, 3), np.int64), np.zeros(3), 0.0, FREE.copy())
    warm = not math.isnan(warm_lam)
    lam_hint = warm_lam if warm else 0.0
    fixed = warm_fixed.copy() if warm else FREE.copy()
    lam, point, pulls = 0.0, np.zeros(3), np.zeros(3)
    settled = False
    for _ in range(5):
        found, lam, point = _multiplier_on_face(Qu, u, K, k, k0, b2, fixed, lam_hint)
        if not found and _any_held(fixed) and warm:  # the warm face is out of reach: start cold
            warm, fixed = False, FREE.copy()
            found, lam, point = _multiplier_on_face(Qu, u, K, k, k0, b2, fixed, lam_hint)
        if not found:
            return none
        pulls = _bound_pulls(Qu, u, K, k, lam, point, fixed)
        worst, worst_out = -1, 0.0
        for i in range(3):
            if math.isnan(fixed[i]):
                out = max(-point[i], point[i] - (counts[i] - 1))
                if worst < 0 or out > worst_out:
                    worst, worst_out = i, out
        wrong = -1
        for i in range(3):
            if not math.isnan(fixed[i]) and pulls[i] <= 0.0:
                wrong = i
                break
        if worst >= 0 and worst_out > 0.0:
            fixed[worst] = 0.0 if point[worst] < 0.0 else float(counts[worst] - 1)
        elif wrong >= 0:
            fixed[wrong] = np.nan
        else:
            settled = True
            break
        lam_hint = lam if lam != 0.0 else lam_hint
    if not settled:
        return none
    points = np.empty((24, 3), np.int64)
    n = _roundings(point, counts, points, 0)
    if lam > 0.0:
        for factor in (2.0, 8.0):
            n = _roundings(_lagrangian_point(Qu, u, K, k, factor * lam, fixed)[1], counts,
                           points, n)
    box_lin, box_const = _box_terms(pulls, fixed)
    return True, lam, points[:n], box_lin, box_const, fixed


@jit
def _any_held(fixed):
    return not (math.isnan(fixed[0]) and math.isnan(fixed[1]) and math.isnan(fixed[2]))


@jit
def _bound_pulls(Qu, u, K, k, lam, point, fixed):
    """For each held axis, how hard its bound holds it (its KKT multiplier, up to a factor
    2; negative where the bound pulls the wrong way): the half gradient ``G`` of
    ``q + lam C`` at the face's solution, ``G`` at a lower bound, ``-G`` at the top. Free
    axes: 0."""
    pulls = np.zeros(3)
    for i in range(3):
        if not math.isnan(fixed[i]):
            g = 0.0
            for j in range(3):
                g += Qu[i, j] * (point[j] - u[j]) + lam * K[i, j] * point[j]
            g += lam * k[i]
            pulls[i] = g if fixed[i] == 0.0 else -g
    return pulls


@jit
def _box_terms(pulls, fixed):
    """``(l, l0)``: the box's multiplier terms of the Lagrangian, ``2 l.u + l0``, which is
    at most 0 on the box: an axis held at 0 adds ``-2 G u``, one held at its top
    ``-2 G (u - top)`` (``G`` of :func:`_bound_pulls`, where it pulls the right way). With
    them the Lagrangian's ellipsoid closes around the boxed optimum.
    """
    lin, const = np.zeros(3), 0.0
    for i in range(3):
        if not math.isnan(fixed[i]) and pulls[i] > 0.0:
            g = pulls[i] if fixed[i] == 0.0 else -pulls[i]
            lin[i] = -g
            const += 2.0 * g * fixed[i]
    return lin, const


@jit
def _multiplier_on_face(Qu, u, K, k, k0, b2, fixed, lam_hint):
    """``(found, lam, p)`` with ``C(p) <= b2`` within ``_MULTIPLIER_RTOL`` (or ``lam = 0``
    where the budget does not bind on this face): safeguarded Newton on ``C(p(lam)) = b2``,
    which falls as ``lam`` grows. ``found`` is False if ``C`` stays above ``b2``; a
    ``lam_hint`` of 0 is none."""
    M, p = _lagrangian_point(Qu, u, K, k, 0.0, fixed)
    if swing_quadratic(K, k, k0, p[0], p[1], p[2]) <= b2:
        return True, 0.0, p
    scale = _lambda_scale(Qu, K)
    lam = lam_hint if lam_hint != 0.0 and lam_hint < _LAMBDA_LIMIT * scale else scale
    lo, hi = 0.0, math.inf
    point = p
    found = False
    grad = np.zeros(3)
    for _ in range(40):
        M, p = _lagrangian_point(Qu, u, K, k, lam, fixed)
        excess = swing_quadratic(K, k, k0, p[0], p[1], p[2]) - b2
        if excess <= 0.0:
            hi, point, found = lam, p, True
            if excess >= -_MULTIPLIER_RTOL * b2:
                break
        else:
            lo = lam
        # d C / d lam = 2 (K p + k) . dp,  (Qu + lam K) dp = -(K p + k) on the free axes.
        for i in range(3):
            grad[i] = 0.0 if not math.isnan(fixed[i]) else \
                K[i, 0] * p[0] + K[i, 1] * p[1] + K[i, 2] * p[2] + k[i]
        dp = solve3(M, -grad)
        slope = 2.0 * (grad[0] * dp[0] + grad[1] * dp[1] + grad[2] * dp[2])
        step = lam - excess / slope if slope < 0.0 else math.nan
        if 0.0 < excess <= _MULTIPLIER_RTOL * b2:
            # C is convex in lam, so Newton from below stays below: step just past the root.
            step *= 1.0 + _MULTIPLIER_RTOL
        if lo < step < hi:
            lam = step
        elif hi == math.inf:
            lam *= 4.0
        else:
            lam = math.sqrt(lo * hi) if lo > 0.0 else 0.5 * hi
        if lam > _LAMBDA_LIMIT * scale:  # near there, Qu + lam K is singular
            return False, 0.0, point
    return found, hi, point


@jit
def _roundings(p, counts, out, n):
    """Write the (up to) eight grid points around the real point ``p``, clamped to the grid,
    into ``out`` from row ``n``; returns the next free row."""
    f0, f1, f2 = math.floor(p[0]), math.floor(p[1]), math.floor(p[2])
    for x in (f0, f0 + 1):
        for y in (f1, f1 + 1):
            for z in (f2, f2 + 1):
                out[n, 0] = min(max(x, 0), counts[0] - 1)
                out[n, 1] = min(max(y, 0), counts[1] - 1)
                out[n, 2] = min(max(z, 0), counts[2] - 1)
                n += 1
    return n


@jit
def grid_multiplier(Qu, u, K, k, k0, b2, counts, lam_hint):
    """``(lam, points)``: a multiplier and the grid minimizers of ``q + lam C`` met on the
    way (feasible ones tighten the bound). Geometric bisection between a ``lam`` whose grid
    minimizer breaks the budget and one whose minimizer keeps it (five steps); a
    ``lam_hint`` of 0 or NaN is none."""
    scale = _lambda_scale(Qu, K)
    lam = lam_hint if lam_hint != 0.0 and not math.isnan(lam_hint) else scale
    points = np.empty((17, 3), np.int64)
    n = 0
    lo = hi = math.nan
    for _ in range(12):
        n, feasible = _grid_point(Qu, u, K, k, k0, b2, counts, lam, points, n)
        if feasible:
            hi = lam
            if not math.isnan(lo):
                break
            lam *= 0.25
        else:
            lo = lam
            if not math.isnan(hi):
                break
            lam *= 4.0
    if math.isnan(lo) or math.isnan(hi):
        return (hi if not math.isnan(hi) else 0.0), points[:n]
    for _ in range(5):
        mid = math.sqrt(lo * hi)
        n, feasible = _grid_point(Qu, u, K, k, k0, b2, counts, mid, points, n)
        if feasible:
            hi = mid
        else:
            lo = mid
    return hi, points[:n]


@jit
def _grid_point(Qu, u, K, k, k0, b2, counts, lam, points, n):
    """The grid minimizer of ``q + lam C``, written to row ``n`` of ``points``; returns the
    next row and whether it keeps the budget."""
    M, p_real = _lagrangian_point(Qu, u, K, k, lam, FREE)
    x, y, z = exact_grid_argmax_one(M, p_real, counts)
    points[n, 0], points[n, 1], points[n, 2] = x, y, z
    return n + 1, swing_quadratic(K, k, k0, x, y, z) <= b2
