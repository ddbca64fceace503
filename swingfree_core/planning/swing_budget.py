"""The swing budget: greedy actions whose predicted swing stays within ``max_swing_deg``.

The predicted swing of a state is the amplitude the load would reach as a free linear
pendulum, ``A(s) = sqrt(|eta|^2 + |eta_dot|^2 / omega^2)``, ``omega^2 = g / L`` (the arrival
rule's amplitude). It bounds the swing angle itself, ``|eta| <= A``, and it is what a swing
has become once it cannot be undone within one step: the next step's angle barely depends on
the action (0.06 deg at most), its rate does. With the budget ``b`` the greedy rule becomes::

    maximize V(P(s, a))  over grid actions a  with  A(P(s, a)) <= b

A state already beyond the budget (a start or a disturbance) is held to its own predicted
swing instead: the swing may not grow, and the value, which damps it, chooses among the
actions that keep it from growing (the planner does this, :class:`..greedy.GreedyPlanner`).
When no grid action satisfies the constraint at all, the action of least predicted swing is
taken, the value breaking near-ties (``FALLBACK_VALUE_WEIGHT``).

Both are exact on the grid. The planning model's next state is affine in the action, so
``A(P(s, a))^2 = C(u)`` is a convex quadratic of the grid index ``u`` (rank 2: only the two
angle rows of the action matter), and the value loss is the positive definite ``q(u)`` of
:mod:`swingfree_core.planning.argmax`:

1. The unconstrained optimum; if it satisfies the budget it is the answer.
2. A multiplier ``lam``: geometric bisection on the grid minimizers of ``q + lam C`` (the
   unconstrained solver again), between one that breaks the budget and one that keeps it.
   The feasible minimizers met on the way bound the answer, ``q <= r^2``.
3. If none was feasible, the grid minimizer of ``C + eps q``: if even that breaks the budget
   it is the fallback answer, otherwise it gives the bound.
4. Every feasible ``u`` with ``q(u) <= r^2`` has ``q + lam (C - b^2) <= r^2``, an ellipsoid
   that is small for a good multiplier. Its x-range is exact (minimizing over y, with z in
   the grid's range); at each x so is its y-range; at each (x, y), ``C <= b^2`` is an interval
   in z and ``q`` a convex parabola in z, so the best feasible z is the rounding of the
   parabola's vertex clamped into the interval. The best of these is the answer.

The previous step's answer and multiplier (``hint``, ``lam_hint``) only make it faster.
"""

from __future__ import annotations

import math

import numpy as np

from .argmax_scalar import _q, _solve3, exact_grid_argmax_one, quadratic_from_affine
from .arrival import swing_amplitude_sq

__all__ = ['budget_quadratic', 'constrained_argmax_one', 'brute_force_budget_argmax',
           'effective_budget2',
           'FALLBACK_VALUE_WEIGHT', 'SWING_ROWS']

#: Weight of the value loss, relative to the scales of the two quadratics and to the grid's
#: extent, in the fallback objective ``C + eps q`` (:func:`_fallback_weight`).
FALLBACK_VALUE_WEIGHT = 1e-2
SWING_ROWS = (6, 7, 8, 9)
_SLACK = 1e-9
_NEIGHBOURS = [(i, j, m) for i in (-1, 0, 1) for j in (-1, 0, 1) for m in (-1, 0, 1)]


def budget_quadratic(c, B, lower, step, omega2):
    """``K`` (3x3), ``k`` (3,), ``k0`` with ``A(c + B a)^2 = u^T K u + 2 k.u + k0``,
    ``a = lower + step u`` (plain floats)."""
    K = [[0.0] * 3 for _ in range(3)]
    k = [0.0, 0.0, 0.0]
    k0 = 0.0
    for j in SWING_ROWS:
        d = 1.0 if j < 8 else 1.0 / omega2
        row = B[j]
        e = c[j] + row[0] * lower[0] + row[1] * lower[1] + row[2] * lower[2]
        f = (row[0] * step, row[1] * step, row[2] * step)
        k0 += d * e * e
        for i in range(3):
            k[i] += d * e * f[i]
            for m in range(3):
                K[i][m] += d * f[i] * f[m]
    return K, k, k0


def _c(K, k, k0, x, y, z):
    return (K[0][0] * x * x + K[1][1] * y * y + K[2][2] * z * z
            + 2.0 * (K[0][1] * x * y + K[0][2] * x * z + K[1][2] * y * z
                     + k[0] * x + k[1] * y + k[2] * z) + k0)


def _interval(a, b, c):
    """``{t : a t^2 + 2 b t + c <= 0}`` for ``a >= 0`` as (lo, hi); None if empty."""
    if a <= 0.0:
        if b == 0.0:
            return (-math.inf, math.inf) if c <= 0.0 else None
        t = -c / (2.0 * b)
        return (-math.inf, t) if b > 0 else (t, math.inf)
    disc = b * b - a * c
    if disc < 0.0:
        return None
    root = math.sqrt(disc)
    q = -(b + math.copysign(root, b)) if b != 0.0 else root
    r1, r2 = (q / a, c / q) if q != 0.0 else (0.0, 0.0)
    return (r1, r2) if r1 <= r2 else (r2, r1)


def _widen(lo, hi):
    pad = _SLACK * (1.0 + abs(lo) + abs(hi)) + 1e-9
    return lo - pad, hi + pad


def constrained_argmax_one(Qu, u, counts, K, k, k0, b2, hint=None, lam_hint=None):
    """Grid indices minimizing ``q`` subject to ``C <= b2``; see the module for the method.

    Returns ``(index, feasible, multiplier)``: ``feasible`` is False when no grid point meets
    the budget and ``index`` is the fallback (least predicted swing). ``hint`` (any grid
    index) and ``lam_hint`` (a multiplier), the previous step's, only speed it up.
    """
    best0 = exact_grid_argmax_one(Qu, u, counts)
    if _c(K, k, k0, *best0) <= b2:
        return best0, True, lam_hint
    ux, uy, uz = u
    hi = [n - 1 for n in counts]

    def q_of(p):
        return _q(Qu, p[0] - ux, p[1] - uy, p[2] - uz)

    lam, lagrangian_points = _multiplier(Qu, u, K, k, k0, b2, counts, lam_hint)
    feasible = [p for p in lagrangian_points if _c(K, k, k0, *p) <= b2]
    if not feasible:
        fallback = _least_swing(Qu, u, K, k, counts)
        if _c(K, k, k0, *fallback) > b2:
            return fallback, False, lam_hint
        feasible = [fallback]
    candidates = _entry_roundings(best0, feasible[0], K, k, k0, b2, hi)
    if hint is not None:
        candidates += [tuple(min(max(hint[i] + d[i], 0), hi[i]) for i in range(3))
                       for d in _NEIGHBOURS]
    best, best_q = feasible[0], q_of(feasible[0])
    for p in feasible + candidates:
        if _c(K, k, k0, *p) <= b2:
            qp = q_of(p)
            if qp < best_q:
                best, best_q = p, qp
    r2 = best_q * (1.0 + _SLACK) + 1e-12

    # Every feasible u with q(u) <= r2 has L(u) = q(u) + lam (C(u) - b2) <= r2: enumerate
    # that ellipsoid, u^T M u + 2 m.u + m0 <= 0, which is small for a good multiplier.
    M = [[Qu[i][j] + lam * K[i][j] for j in range(3)] for i in range(3)]
    m = [-(Qu[i][0] * ux + Qu[i][1] * uy + Qu[i][2] * uz) + lam * k[i] for i in range(3)]
    m0 = _q(Qu, ux, uy, uz) + lam * (k0 - b2) - r2
    q02, q12, q22 = Qu[0][2], Qu[1][2], Qu[2][2]
    c_const = k0 - b2
    xr = _x_range(M, m, m0, hi[2])
    if xr is None:
        return (int(best[0]), int(best[1]), int(best[2])), True, lam
    K00, K01, K02, K11, K12, K22 = K[0][0], K[0][1], K[0][2], K[1][1], K[1][2], K[2][2]
    M00, M01, M02, M11, M12, M22 = M[0][0], M[0][1], M[0][2], M[1][1], M[1][2], M[2][2]
    for x in range(max(math.ceil(xr[0]), 0), min(math.floor(xr[1]), hi[0]) + 1):
        dx = x - ux
        y_range = _y_range(M, m, m0, x, hi[2])
        if y_range is None:
            continue
        for y in range(max(math.ceil(y_range[0]), 0), min(math.floor(y_range[1]), hi[1]) + 1):
            zc = _interval(K22, K02 * x + K12 * y + k[2],
                           K00 * x * x + 2.0 * K01 * x * y + K11 * y * y
                           + 2.0 * (k[0] * x + k[1] * y) + c_const)
            if zc is None:
                continue
            zl = _interval(M22, M02 * x + M12 * y + m[2],
                           M00 * x * x + 2.0 * M01 * x * y + M11 * y * y
                           + 2.0 * (m[0] * x + m[1] * y) + m0)
            if zl is None:
                continue
            z_lo = max(math.ceil(max(zc[0], zl[0] - 1e-6)), 0)
            z_hi = min(math.floor(min(zc[1], zl[1] + 1e-6)), hi[2])
            if z_lo > z_hi:
                continue
            dy = y - uy
            zv = round(uz - (q02 * dx + q12 * dy) / q22)
            z = z_lo if zv < z_lo else z_hi if zv > z_hi else zv
            if _c(K, k, k0, x, y, z) > b2:
                continue
            qv = _q(Qu, dx, dy, z - uz)
            if qv < best_q:
                best, best_q = (x, y, z), qv
    return (int(best[0]), int(best[1]), int(best[2])), True, lam


def _multiplier(Qu, u, K, k, k0, b2, counts, lam_hint, steps: int = 5):
    """A multiplier ``lam`` for the bound, and the grid minimizers of ``q + lam C`` met on
    the way (feasible ones tighten the bound). Geometric bisection between a ``lam`` whose
    minimizer breaks the budget and one whose minimizer keeps it."""
    scale = (Qu[0][0] + Qu[1][1] + Qu[2][2]) / (K[0][0] + K[1][1] + K[2][2])
    lam = lam_hint if lam_hint else scale
    points = []

    def feasible_at(lam):
        M = [[Qu[i][j] + lam * K[i][j] for j in range(3)] for i in range(3)]
        rhs = [Qu[i][0] * u[0] + Qu[i][1] * u[1] + Qu[i][2] * u[2] - lam * k[i]
               for i in range(3)]
        p = exact_grid_argmax_one(M, _solve3(M, rhs), counts)
        points.append(p)
        return _c(K, k, k0, *p) <= b2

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


def _range_2d(A, B, C, d, e, f, s_max):
    """The range of t over ``{(t, s) : A t^2 + 2 B t s + C s^2 + 2 d t + 2 e s + f <= 0,
    0 <= s <= s_max}`` (a positive semidefinite form with A > 0), widened a little, as
    (lo, hi); None if the set is empty; (-inf, inf) if t is unbounded.

    At fixed s the t-interval is ``(-(B s + d) +- sqrt(D(s))) / A`` with the concave
    ``D(s) = (B s + d)^2 - A (C s^2 + 2 e s + f)``; its ends are concave and convex in s, so
    their extremes lie at the ends of the s-range or where their derivative vanishes, which
    is a quadratic equation in s.
    """
    if A <= 0.0:
        return -math.inf, math.inf
    alpha, beta, gamma = B * B - A * C, B * d - A * e, d * d - A * f
    sr = _interval(-alpha, -beta, -gamma)
    if sr is None:
        return None
    s_lo, s_hi = max(sr[0], 0.0), min(sr[1], float(s_max))
    if s_lo > s_hi:
        return None
    candidates = [s_lo, s_hi]
    # Stationary points: (alpha s + beta)^2 = B^2 D(s), i.e. alpha mu s^2 + 2 beta mu s
    # + beta^2 - B^2 gamma = 0 with mu = alpha - B^2 = -A C.
    mu = alpha - B * B
    roots = _roots(alpha * mu, beta * mu, beta * beta - B * B * gamma)
    candidates += [r for r in roots if s_lo <= r <= s_hi]
    lo, hi = math.inf, -math.inf
    for sv in candidates:
        root = math.sqrt(max(alpha * sv * sv + 2.0 * beta * sv + gamma, 0.0))
        centre = -(B * sv + d)
        lo = min(lo, (centre - root) / A)
        hi = max(hi, (centre + root) / A)
    return _widen(lo, hi)


def _roots(a, b, c):
    """Real roots of ``a s^2 + 2 b s + c = 0``."""
    if a == 0.0:
        return [] if b == 0.0 else [-c / (2.0 * b)]
    disc = b * b - a * c
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    return [(-b - root) / a, (-b + root) / a]


def _y_range(K, k, c0, x, z_max):
    """Range of y with some z in [0, z_max] and ``u^T K u + 2 k.u + c0 <= 0`` at this x."""
    return _range_2d(K[1][1], K[1][2], K[2][2], K[0][1] * x + k[1], K[0][2] * x + k[2],
                     K[0][0] * x * x + 2.0 * k[0] * x + c0, z_max)


def _x_range(K, k, c0, z_max):
    """Range of x with some real y and z in [0, z_max] and ``u^T K u + 2 k.u + c0 <= 0``
    (minimizing over y first: a superset)."""
    if K[1][1] <= 0.0:
        return -math.inf, math.inf
    g = 1.0 / K[1][1]
    return _range_2d(K[0][0] - K[0][1] * K[0][1] * g, K[0][2] - K[0][1] * K[1][2] * g,
                     K[2][2] - K[1][2] * K[1][2] * g, k[0] - K[0][1] * k[1] * g,
                     k[2] - K[1][2] * k[1] * g, c0 - k[1] * k[1] * g, z_max)


def _entry_roundings(inside_from, feasible, K, k, k0, b2, hi):
    """Grid points around where the segment from ``inside_from`` to ``feasible`` enters the
    budget."""
    d = [feasible[i] - inside_from[i] for i in range(3)]
    p0 = inside_from
    a = _c(K, [0.0, 0.0, 0.0], 0.0, *d)
    b = (K[0][0] * p0[0] * d[0] + K[1][1] * p0[1] * d[1] + K[2][2] * p0[2] * d[2]
         + K[0][1] * (p0[0] * d[1] + p0[1] * d[0]) + K[0][2] * (p0[0] * d[2] + p0[2] * d[0])
         + K[1][2] * (p0[1] * d[2] + p0[2] * d[1]) + k[0] * d[0] + k[1] * d[1] + k[2] * d[2])
    span = _interval(a, b, _c(K, k, k0, *p0) - b2)
    if span is None or span[1] < 0.0 or span[0] > 1.0:
        return []
    t = min(max(span[0], 0.0), 1.0)
    point = [p0[i] + t * d[i] for i in range(3)]
    out = []
    for fx in (math.floor, math.ceil):
        for fy in (math.floor, math.ceil):
            for fz in (math.floor, math.ceil):
                out.append(tuple(min(max(int(f(point[i])), 0), hi[i])
                                 for i, f in enumerate((fx, fy, fz))))
    return out


def _least_swing(Qu, u, K, k, counts):
    """The grid minimizer of ``C + eps q``: the least predicted swing, the value breaking
    near-ties."""
    eps = _fallback_weight(K, Qu, u, counts)
    # C + eps q = (u - m)^T (K + eps Qu) (u - m) + const; m solves (K + eps Qu) m = eps Qu u* - k.
    M = [[K[i][j] + eps * Qu[i][j] for j in range(3)] for i in range(3)]
    rhs = [eps * (Qu[i][0] * u[0] + Qu[i][1] * u[1] + Qu[i][2] * u[2]) - k[i] for i in range(3)]
    return exact_grid_argmax_one(M, _solve3(M, rhs), counts)


def _fallback_weight(K, Qu, u, counts) -> float:
    """``eps`` of the fallback objective ``C + eps q``: ``q`` grows with the squared distance
    from the value's own optimum ``u``, which can lie far outside the grid, so the weight is
    scaled down by that distance; ``eps q`` then stays a tie-breaker on the grid."""
    far = sum(max(0.0, -x, x - (n - 1)) ** 2 + (n - 1) ** 2 for x, n in zip(u, counts))
    return FALLBACK_VALUE_WEIGHT * (K[0][0] + K[1][1] + K[2][2]) / (
        (Qu[0][0] + Qu[1][1] + Qu[2][2]) * far)


def effective_budget2(state, budget2: float, omega2: float) -> float:
    """The squared budget a step is held to: the budget, or the state's own predicted swing
    where that is beyond it (the swing may not grow)."""
    now = (state[6] * state[6] + state[7] * state[7]
           + (state[8] * state[8] + state[9] * state[9]) / omega2)
    return max(budget2, float(now))


def brute_force_budget_argmax(value, grid, model, state, max_swing_rad: float,
                              hold_own_swing: bool = True):
    """Reference for one state: every grid action stepped through ``model``; the best value
    among those within the budget (:func:`effective_budget2` unless ``hold_own_swing`` is
    False), else the least ``C + eps q``. Returns (index, feasible)."""
    actions = np.concatenate(list(grid.chunks(1 << 20)))
    nxt = model.step(np.asarray(state, float)[None, :], actions)
    omega2 = model.load.gravity / model.load.cable_length
    amp2 = swing_amplitude_sq(nxt, omega2)
    values = value(nxt)
    budget2 = max_swing_rad ** 2
    if hold_own_swing:
        budget2 = effective_budget2(np.asarray(state, float), budget2, omega2)
    feasible = amp2 <= budget2
    if np.any(feasible):
        k = int(np.argmax(np.where(feasible, values, -np.inf)))
    else:
        c, B = model.affine_one(state)
        lower, step = grid.lower.tolist(), grid.step
        Qu, u = quadratic_from_affine(c, B, value.weight_terms, lower, step)
        K, _, _ = budget_quadratic(c, B, lower, step, omega2)
        # q = (value at the unconstrained optimum) - V, so C + eps q ranks as C - eps V.
        k = int(np.argmin(amp2 - _fallback_weight(K, Qu, u, grid.counts) * values))
    idx = np.unravel_index(k, tuple(grid.counts))
    return tuple(int(i) for i in idx), bool(np.any(feasible))
