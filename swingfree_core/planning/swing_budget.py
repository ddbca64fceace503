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
2. A multiplier ``lam`` and feasible grid points, which bound the answer, ``q <= r^2``
   (:mod:`.budget_multiplier`): the multiplier of the problem over real actions in the
   grid's box, and the grid points around its solution; where that cannot help, geometric
   bisection on the grid minimizers of ``q + lam C``.
3. If no point was feasible, the grid minimizer of ``C + eps q``: if even that breaks the
   budget it is the fallback answer, otherwise it gives the bound.
4. Every feasible ``u`` with ``q(u) <= r^2`` has ``L(u) = q + lam (C - b^2) + box <= r^2``
   (``box``: the bounds' KKT terms, at most 0 in the box), an ellipsoid that is small for a
   good multiplier, and lies in ``q <= r^2`` and ``C <= b^2``. The x-range common to the
   three is exact (:mod:`.quadric_ranges`; minimizing over y, with z in the grid's range); at
   each x so is the common y-range; at each (x, y) the budget and the ellipsoid are
   intervals in z and ``q`` a convex parabola in z, so the best feasible z is the rounding of
   the parabola's vertex clamped into both. The best of these is the answer; numpy searches
   the large regions.

The previous step's answer and warm start (``hint``, ``warm``: its multiplier and the box
bounds that held) only make it faster.
"""

from __future__ import annotations

import math

import numpy as np

from .argmax_scalar import _q, _solve3, exact_grid_argmax_one, quadratic_from_affine
from .arrival import swing_amplitude_sq, swing_amplitude_sq_one
from .budget_multiplier import continuous_multiplier, grid_multiplier
from .budget_multiplier import swing_quadratic as _c
from .quadric_ranges import quadratic_interval, x_range, y_range

__all__ = ['budget_quadratic', 'constrained_argmax_one', 'brute_force_budget_argmax',
           'effective_budget2',
           'FALLBACK_VALUE_WEIGHT', 'SWING_ROWS']

#: Weight of the value loss, relative to the scales of the two quadratics and to the grid's
#: extent, in the fallback objective ``C + eps q`` (:func:`_fallback_weight`).
FALLBACK_VALUE_WEIGHT = 1e-2
SWING_ROWS = (6, 7, 8, 9)
_SLACK = 1e-9
#: From this many (x, y) points on, the region is searched with numpy (fixed cost ~0.1 ms).
_NUMPY_FROM = 48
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


def constrained_argmax_one(Qu, u, counts, K, k, k0, b2, hint=None, warm=None,
                           best0=None):
    """Grid indices minimizing ``q`` subject to ``C <= b2``; see the module for the method.

    Returns ``(index, feasible, warm)``: ``feasible`` is False when no grid point meets the
    budget and ``index`` is the fallback (least predicted swing); ``warm`` is the warm start
    for the next state. ``hint`` (any grid index) and ``warm``, the previous step's, only
    speed it up; so does ``best0``, the unconstrained grid minimizer when the caller has it.
    """
    if best0 is None:
        best0 = exact_grid_argmax_one(Qu, u, counts)
    if _c(K, k, k0, *best0) <= b2:
        return best0, True, warm
    ux, uy, uz = u
    hi = [n - 1 for n in counts]

    def q_of(p):
        return _q(Qu, p[0] - ux, p[1] - uy, p[2] - uz)

    found = continuous_multiplier(Qu, u, K, k, k0, b2, counts, warm)
    feasible = [p for p in found[1] if _c(K, k, k0, *p) <= b2] if found else []
    box_lin, box_const = [0.0, 0.0, 0.0], 0.0
    if found and feasible:
        lam, _, (box_lin, box_const), warm = found
    else:
        lam, lagrangian_points = grid_multiplier(Qu, u, K, k, k0, b2, counts,
                                                 warm[0] if warm else None)
        feasible = [p for p in lagrangian_points if _c(K, k, k0, *p) <= b2]
        warm = (lam, {})
    if not feasible:
        fallback = _least_swing(Qu, u, K, k, counts)
        if _c(K, k, k0, *fallback) > b2:
            return fallback, False, warm
        feasible = [fallback]
    candidates = _entry_roundings(best0, feasible[0], K, k, k0, b2, hi)
    if hint is not None and not (found and feasible):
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
    m = [-(Qu[i][0] * ux + Qu[i][1] * uy + Qu[i][2] * uz) + lam * k[i] + box_lin[i]
         for i in range(3)]
    m0 = _q(Qu, ux, uy, uz) + lam * (k0 - b2) + box_const - r2
    # The answer also lies in q <= r2 and in C <= b2: their ranges cut the ellipsoid's, which
    # reaches far beyond the budget and deep inside it (L is flat across the boundary).
    regions = [(M, m, m0),
               (Qu, [-(Qu[i][0] * ux + Qu[i][1] * uy + Qu[i][2] * uz) for i in range(3)],
                _q(Qu, ux, uy, uz) - r2),
               (K, k, k0 - b2)]
    x_lo, x_hi = 0, hi[0]
    for region in regions:
        xr = x_range(*region, hi[2])
        if xr is None:
            return (int(best[0]), int(best[1]), int(best[2])), True, warm
        x_lo, x_hi = max(x_lo, math.ceil(xr[0])), min(x_hi, math.floor(xr[1]))
    slices = []
    for x in range(x_lo, x_hi + 1):
        y_lo, y_hi = 0, hi[1]
        for region in regions:
            ys = y_range(*region, x, hi[2])
            if ys is None:
                break
            y_lo, y_hi = max(y_lo, math.ceil(ys[0])), min(y_hi, math.floor(ys[1]))
        else:
            if y_lo <= y_hi:
                slices.append((x, y_lo, y_hi))
    count = sum(y_hi - y_lo + 1 for _, y_lo, y_hi in slices)
    search = _best_on_slices_numpy if count > _NUMPY_FROM and K[2][2] > 0.0 and M[2][2] > 0.0 \
        else _best_on_slices
    found = search(slices, Qu, u, K, k, k0 - b2, M, m, m0, hi[2], best_q)
    if found is not None:
        best = found
    return (int(best[0]), int(best[1]), int(best[2])), True, warm


def _best_on_slices(slices, Qu, u, K, k, c_const, M, m, m0, z_top, best_q):
    """The grid point of least ``q`` below ``best_q`` with ``C <= b2`` and in the region
    ``L <= 0`` over the (x, y) slices ``(x, y_lo, y_hi)``, or None. At each (x, y) both are
    intervals in z, and ``q`` a parabola in z: its vertex, rounded and clamped."""
    ux, uy, uz = u
    q02, q12, q22 = Qu[0][2], Qu[1][2], Qu[2][2]
    K00, K01, K02, K11, K12, K22 = K[0][0], K[0][1], K[0][2], K[1][1], K[1][2], K[2][2]
    M00, M01, M02, M11, M12, M22 = M[0][0], M[0][1], M[0][2], M[1][1], M[1][2], M[2][2]
    best = None
    for x, y_lo, y_hi in slices:
        dx = x - ux
        for y in range(y_lo, y_hi + 1):
            zc = quadratic_interval(
                K22, K02 * x + K12 * y + k[2],
                K00 * x * x + 2.0 * K01 * x * y + K11 * y * y
                + 2.0 * (k[0] * x + k[1] * y) + c_const)
            if zc is None:
                continue
            zl = quadratic_interval(
                M22, M02 * x + M12 * y + m[2],
                M00 * x * x + 2.0 * M01 * x * y + M11 * y * y
                + 2.0 * (m[0] * x + m[1] * y) + m0)
            if zl is None:
                continue
            z_lo = max(math.ceil(max(zc[0], zl[0] - 1e-6)), 0)
            z_hi = min(math.floor(min(zc[1], zl[1] + 1e-6)), z_top)
            if z_lo > z_hi:
                continue
            dy = y - uy
            zv = round(uz - (q02 * dx + q12 * dy) / q22)
            z = z_lo if zv < z_lo else z_hi if zv > z_hi else zv
            if _c(K, k, c_const, x, y, z) > 0.0:
                continue
            qv = _q(Qu, dx, dy, z - uz)
            if qv < best_q:
                best, best_q = (x, y, z), qv
    return best


def _best_on_slices_numpy(slices, Qu, u, K, k, c_const, M, m, m0, z_top, best_q):
    """:func:`_best_on_slices` for many points at once, the same arithmetic in numpy (needs
    ``K[2][2] > 0`` and ``M[2][2] > 0``)."""
    ux, uy, uz = u
    n = np.array([y_hi - y_lo + 1 for _, y_lo, y_hi in slices])
    x = np.repeat(np.array([s[0] for s in slices], float), n)
    starts = np.repeat(np.array([s[1] for s in slices], float) - np.cumsum(n) + n, n)
    y = starts + np.arange(len(x))
    K00, K01, K02, K11, K12, K22 = K[0][0], K[0][1], K[0][2], K[1][1], K[1][2], K[2][2]
    M00, M01, M02, M11, M12, M22 = M[0][0], M[0][1], M[0][2], M[1][1], M[1][2], M[2][2]
    zc_lo, zc_hi = _intervals(K22, K02 * x + K12 * y + k[2],
                              K00 * x * x + 2.0 * K01 * x * y + K11 * y * y
                              + 2.0 * (k[0] * x + k[1] * y) + c_const)
    zl_lo, zl_hi = _intervals(M22, M02 * x + M12 * y + m[2],
                              M00 * x * x + 2.0 * M01 * x * y + M11 * y * y
                              + 2.0 * (m[0] * x + m[1] * y) + m0)
    with np.errstate(invalid='ignore'):
        z_lo = np.maximum(np.ceil(np.maximum(zc_lo, zl_lo - 1e-6)), 0.0)
        z_hi = np.minimum(np.floor(np.minimum(zc_hi, zl_hi + 1e-6)), float(z_top))
    dx, dy = x - ux, y - uy
    z = np.clip(np.rint(uz - (Qu[0][2] * dx + Qu[1][2] * dy) / Qu[2][2]), z_lo, z_hi)
    c = (K00 * x * x + K11 * y * y + K22 * z * z
         + 2.0 * (K01 * x * y + K02 * x * z + K12 * y * z + k[0] * x + k[1] * y + k[2] * z)
         + c_const)
    dz = z - uz
    q = (Qu[0][0] * dx * dx + Qu[1][1] * dy * dy + Qu[2][2] * dz * dz
         + 2.0 * (Qu[0][1] * dx * dy + Qu[0][2] * dx * dz + Qu[1][2] * dy * dz))
    q[~((z_lo <= z_hi) & (c <= 0.0))] = np.inf
    i = int(np.argmin(q))
    return (int(x[i]), int(y[i]), int(z[i])) if q[i] < best_q else None


def _intervals(a, b, c):
    """:func:`quadratic_interval` for ``a > 0`` over arrays ``b``, ``c``; NaN where empty."""
    with np.errstate(invalid='ignore', divide='ignore'):
        root = np.sqrt(b * b - a * c)
        q = np.where(b != 0.0, -(b + np.copysign(root, b)), root)
        r1, r2 = q / a, np.where(q != 0.0, c / q, 0.0)
        r1 = np.where(q != 0.0, r1, 0.0)
    return np.minimum(r1, r2), np.maximum(r1, r2)


def _entry_roundings(inside_from, feasible, K, k, k0, b2, hi):
    """Grid points around where the segment from ``inside_from`` to ``feasible`` enters the
    budget."""
    d = [feasible[i] - inside_from[i] for i in range(3)]
    p0 = inside_from
    a = _c(K, [0.0, 0.0, 0.0], 0.0, *d)
    b = (K[0][0] * p0[0] * d[0] + K[1][1] * p0[1] * d[1] + K[2][2] * p0[2] * d[2]
         + K[0][1] * (p0[0] * d[1] + p0[1] * d[0]) + K[0][2] * (p0[0] * d[2] + p0[2] * d[0])
         + K[1][2] * (p0[1] * d[2] + p0[2] * d[1]) + k[0] * d[0] + k[1] * d[1] + k[2] * d[2])
    span = quadratic_interval(a, b, _c(K, k, k0, *p0) - b2)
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
    where that is beyond it (a start, a knock, a model that is not the planning model): the
    swing may not grow.

    Demanding that it shrink instead (``b + 0.9 (A - b)`` per step, the no-growth rule where
    no action can) recovers more slowly and sends some plans into orbit around the goal:
    at a pendulum's turning point one step's action barely changes its amplitude, and the
    value, held to the boundary, trades the goal for it (``docs/method.md``).
    """
    return max(budget2, float(swing_amplitude_sq_one(state[6:10], omega2)))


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
