"""Multipliers for the swing budget's exact grid search (:mod:`.swing_budget`).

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
  again, ~50-500 us each).
"""

from __future__ import annotations

import math

from .argmax_scalar import _solve3, exact_grid_argmax_one

__all__ = ['swing_quadratic', 'continuous_multiplier', 'grid_multiplier']

#: Newton on the multiplier stops once the constrained point's ``C`` is within this fraction
#: of ``b^2``: the bound only needs a near-optimal multiplier.
_MULTIPLIER_RTOL = 1e-4
#: Beyond this multiple of ``trace Qu / trace K`` the budget is taken as out of reach over
#: the reals (``C`` rank 2 makes ``Qu + lam K`` ill-conditioned as ``lam`` grows).
_LAMBDA_LIMIT = 1e6


def swing_quadratic(K, k, k0, x, y, z) -> float:
    """``C(u) = u^T K u + 2 k.u + k0`` at ``u = (x, y, z)``."""
    return (K[0][0] * x * x + K[1][1] * y * y + K[2][2] * z * z
            + 2.0 * (K[0][1] * x * y + K[0][2] * x * z + K[1][2] * y * z
                     + k[0] * x + k[1] * y + k[2] * z) + k0)


def _lambda_scale(Qu, K) -> float:
    """``trace Qu / trace K``: the multiplier at which the two quadratics weigh alike."""
    return (Qu[0][0] + Qu[1][1] + Qu[2][2]) / (K[0][0] + K[1][1] + K[2][2])


def _lagrangian_point(Qu, u, K, k, lam, fixed=None):
    """The real minimizer of ``q + lam C``, ``(Qu + lam K) p = Qu u - lam k``, with the axes
    in ``fixed`` (axis: value) held at their values. Returns the system's matrix (fixed rows
    replaced by unit rows) and ``p``."""
    M = [[Qu[i][j] + lam * K[i][j] for j in range(3)] for i in range(3)]
    rhs = [Qu[i][0] * u[0] + Qu[i][1] * u[1] + Qu[i][2] * u[2] - lam * k[i] for i in range(3)]
    if fixed:
        for i in range(3):
            if i in fixed:
                M[i] = [1.0 if j == i else 0.0 for j in range(3)]
                rhs[i] = fixed[i]
            else:
                for j, v in fixed.items():
                    rhs[i] -= M[i][j] * v
                    M[i][j] = 0.0
    return M, _solve3(M, rhs)


def continuous_multiplier(Qu, u, K, k, k0, b2, counts, warm=None):
    """``(lam, points, box_terms, warm)``: the multiplier of the problem over real ``u`` in
    the grid's box, grid points near its solution (the roundings of the points on the
    multiplier's path from ``lam`` to ``8 lam``, deeper inside the budget), the box's
    multiplier terms (:func:`_box_terms`) and the warm start for the next state; None where
    it cannot help (the budget is infeasible even over the reals, or no active set is found
    in five rounds).

    The box is handled by an active set: the axis whose solution leaves the box furthest is
    held at the bound it crossed, an axis whose bound pulls the wrong way (its KKT
    multiplier is negative) is released, and the multiplier is solved again on that face.
    ``warm``, the previous state's ``(lam, held axes)``, is where both start.
    """
    top = [n - 1 for n in counts]
    lam_hint, fixed = (warm[0], dict(warm[1])) if warm else (None, {})
    for _ in range(5):
        found = _multiplier_on_face(Qu, u, K, k, k0, b2, fixed, lam_hint)
        if found is None and fixed and warm:  # the warm face is out of reach: start cold
            warm, fixed = None, {}
            found = _multiplier_on_face(Qu, u, K, k, k0, b2, fixed, lam_hint)
        if found is None:
            return None
        lam, point = found
        pulls = _bound_pulls(Qu, u, K, k, lam, point, fixed)
        wrong = [i for i, g in pulls.items() if g <= 0.0]
        out = {i: max(-point[i], point[i] - top[i]) for i in range(3) if i not in fixed}
        worst = max(out, key=out.__getitem__, default=None)
        if worst is not None and out[worst] > 0.0:
            fixed[worst] = 0.0 if point[worst] < 0.0 else float(top[worst])
        elif wrong:
            del fixed[wrong[0]]
        else:
            break
        lam_hint = lam or lam_hint
    else:
        return None
    points = _roundings(point, counts)
    if lam > 0.0:
        for factor in (2.0, 8.0):
            points += _roundings(_lagrangian_point(Qu, u, K, k, factor * lam, fixed)[1], counts)
    return lam, points, _box_terms(pulls, fixed), (lam, fixed)


def _bound_pulls(Qu, u, K, k, lam, point, fixed):
    """For each held axis, how hard its bound holds it (its KKT multiplier, up to a factor
    2; negative where the bound pulls the wrong way): the half gradient ``G`` of
    ``q + lam C`` at the face's solution, ``G`` at a lower bound, ``-G`` at the top."""
    pulls = {}
    for i, bound in fixed.items():
        g = sum(Qu[i][j] * (point[j] - u[j]) + lam * K[i][j] * point[j] for j in range(3)) \
            + lam * k[i]
        pulls[i] = g if bound == 0.0 else -g
    return pulls


def _box_terms(pulls, fixed):
    """``(l, l0)``: the box's multiplier terms of the Lagrangian, ``2 l.u + l0``, which is
    at most 0 on the box: an axis held at 0 adds ``-2 G u``, one held at its top
    ``-2 G (u - top)`` (``G`` of :func:`_bound_pulls`, where it pulls the right way). With
    them the Lagrangian's ellipsoid closes around the boxed optimum.
    """
    lin, const = [0.0, 0.0, 0.0], 0.0
    for i, pull in pulls.items():
        if pull > 0.0:
            g = pull if fixed[i] == 0.0 else -pull
            lin[i] = -g
            const += 2.0 * g * fixed[i]
    return lin, const


def _multiplier_on_face(Qu, u, K, k, k0, b2, fixed, lam_hint):
    """``(lam, p)`` with ``C(p) <= b2`` within ``_MULTIPLIER_RTOL`` (or ``lam = 0`` where
    the budget does not bind on this face): safeguarded Newton on ``C(p(lam)) = b2``, which
    falls as ``lam`` grows. None if ``C`` stays above ``b2``."""
    M, p = _lagrangian_point(Qu, u, K, k, 0.0, fixed)
    if swing_quadratic(K, k, k0, *p) <= b2:
        return 0.0, p
    scale = _lambda_scale(Qu, K)
    lam = lam_hint if lam_hint and lam_hint < _LAMBDA_LIMIT * scale else scale
    lo, hi = 0.0, math.inf
    point = None
    for _ in range(40):
        M, p = _lagrangian_point(Qu, u, K, k, lam, fixed)
        excess = swing_quadratic(K, k, k0, *p) - b2
        if excess <= 0.0:
            hi, point = lam, p
            if excess >= -_MULTIPLIER_RTOL * b2:
                break
        else:
            lo = lam
        # d C / d lam = 2 (K p + k) . dp,  (Qu + lam K) dp = -(K p + k) on the free axes.
        grad = [0.0 if i in fixed else
                K[i][0] * p[0] + K[i][1] * p[1] + K[i][2] * p[2] + k[i] for i in range(3)]
        dp = _solve3(M, [-g for g in grad])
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
            return None
    return None if point is None else (hi, point)


def _roundings(p, counts):
    """The (up to) eight grid points around the real point ``p``, clamped to the grid."""
    xs, ys, zs = ([min(max(f, 0), n - 1), min(max(f + 1, 0), n - 1)]
                  for f, n in zip(map(math.floor, p), counts))
    return [(x, y, z) for x in xs for y in ys for z in zs]


def grid_multiplier(Qu, u, K, k, k0, b2, counts, lam_hint, steps: int = 5):
    """``(lam, points)``: a multiplier and the grid minimizers of ``q + lam C`` met on the
    way (feasible ones tighten the bound). Geometric bisection between a ``lam`` whose grid
    minimizer breaks the budget and one whose minimizer keeps it."""
    scale = _lambda_scale(Qu, K)
    lam = lam_hint if lam_hint else scale
    points = []

    def feasible_at(lam):
        M, p_real = _lagrangian_point(Qu, u, K, k, lam)
        p = exact_grid_argmax_one(M, p_real, counts)
        points.append(p)
        return swing_quadratic(K, k, k0, *p) <= b2

    lo = hi = None
    for _ in range(12):
        if feasible_at(lam):
            hi = lam
            if lo is not None:
                break
            lam *= 0.25
        else:
            lo = lam
            if hi is not None:
                break
            lam *= 4.0
    if lo is None or hi is None:
        return (hi if hi is not None else 0.0), points
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        if feasible_at(mid):
            hi = mid
        else:
            lo = mid
    return hi, points
