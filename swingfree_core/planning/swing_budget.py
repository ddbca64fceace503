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
   the parabola's vertex clamped into both. The best of these is the answer.

The search is compiled (numba) scalar code over (3, 3) and (3,) float arrays;
:func:`constrained_argmax_one` is its entry from Python.

The previous step's answer and warm start (``hint``, ``warm``: its multiplier and the box
bounds that held) only make it faster.
"""

from __future__ import annotations

import math

import numpy as np

from .argmax_scalar import (
    exact_grid_argmax_one,
    jit,
    quadratic,
    quadratic_from_affine,
    solve3,
    terms_array,
)
from .arrival import swing_amplitude_sq, swing_amplitude_sq_one
from .budget_multiplier import FREE, continuous_multiplier, grid_multiplier, swing_quadratic
from .quadric_ranges import ceil_at_least, floor_at_most, quadratic_interval, x_range, y_range

__all__ = ['budget_quadratic', 'constrained_argmax_one', 'brute_force_budget_argmax',
           'next_swing2',
           'effective_budget2',
           'FALLBACK_VALUE_WEIGHT', 'SWING_ROWS']

#: Weight of the value loss, relative to the scales of the two quadratics and to the grid's
#: extent, in the fallback objective ``C + eps q`` (:func:`_fallback_weight`).
FALLBACK_VALUE_WEIGHT = 1e-2
SWING_ROWS = (6, 7, 8, 9)
_SLACK = 1e-9
_NEIGHBOURS = np.array([(i, j, m) for i in (-1, 0, 1) for j in (-1, 0, 1) for m in (-1, 0, 1)],
                       np.int64)
_NO_HINT = np.full(3, -1, np.int64)


@jit
def budget_quadratic(c, B, lower, step, omega2):
    """``K`` (3, 3), ``k`` (3,), ``k0`` with ``A(c + B a)^2 = u^T K u + 2 k.u + k0``,
    ``a = lower + step u``."""
    K = np.zeros((3, 3))
    k = np.zeros(3)
    k0 = 0.0
    f = np.empty(3)
    for j in SWING_ROWS:
        d = 1.0 if j < 8 else 1.0 / omega2
        e = c[j] + B[j, 0] * lower[0] + B[j, 1] * lower[1] + B[j, 2] * lower[2]
        for i in range(3):
            f[i] = B[j, i] * step
        k0 += d * e * e
        for i in range(3):
            k[i] += d * e * f[i]
            for m in range(3):
                K[i, m] += d * f[i] * f[m]
    return K, k, k0


@jit
def next_swing2(c, B, lower, step, x, y, z, omega2):
    """Squared predicted swing amplitude [rad^2] of the next state ``c + B a`` for the grid
    action ``(x, y, z)`` (:func:`.arrival.swing_amplitude_sq`)."""
    a0, a1, a2 = lower[0] + step * x, lower[1] + step * y, lower[2] + step * z
    s = np.empty(4)
    for n, j in enumerate(SWING_ROWS):
        s[n] = c[j] + B[j, 0] * a0 + B[j, 1] * a1 + B[j, 2] * a2
    return s[0] * s[0] + s[1] * s[1] + (s[2] * s[2] + s[3] * s[3]) / omega2


def constrained_argmax_one(Qu, u, counts, K, k, k0, b2, hint=None, warm=None,
                           best0=None):
    """Grid indices minimizing ``q`` subject to ``C <= b2``; see the module for the method.

    Returns ``(index, feasible, warm)``: ``feasible`` is False when no grid point meets the
    budget and ``index`` is the fallback (least predicted swing); ``warm`` is the warm start
    for the next state, ``(lam, held axes)``. ``hint`` (any grid index) and ``warm``, the
    previous step's, only speed it up; so does ``best0``, the unconstrained grid minimizer
    when the caller has it.
    """
    counts = np.asarray(counts, np.int64)
    if best0 is None:
        best0 = exact_grid_argmax_one(Qu, u, counts)
    warm_lam, warm_fixed = warm if warm is not None else (math.nan, FREE)
    x, y, z, feasible, lam, fixed = _constrained(
        Qu, u, counts, K, k, k0, b2, _NO_HINT if hint is None else np.asarray(hint, np.int64),
        warm_lam, warm_fixed, best0[0], best0[1], best0[2])
    return (x, y, z), feasible, (warm if math.isnan(lam) else (lam, fixed))


@jit
def _constrained(Qu, u, counts, K, k, k0, b2, hint, warm_lam, warm_fixed, bx, by, bz):
    """:func:`constrained_argmax_one` compiled: ``(x, y, z, feasible, lam, held)``, the warm
    start NaN where it is unchanged."""
    if swing_quadratic(K, k, k0, bx, by, bz) <= b2:
        return bx, by, bz, True, math.nan, warm_fixed
    c_const = k0 - b2
    found, lam, points, box_lin, box_const, fixed = continuous_multiplier(
        Qu, u, K, k, k0, b2, counts, warm_lam, warm_fixed)
    feasible = _within(points, K, k, c_const) if found else points[:0]
    continuous = found and len(feasible) > 0
    if not continuous:
        box_lin, box_const = np.zeros(3), 0.0
        lam, points = grid_multiplier(Qu, u, K, k, k0, b2, counts, warm_lam)
        feasible = _within(points, K, k, c_const)
        fixed = FREE.copy()
    if len(feasible) == 0:
        fx, fy, fz = _least_swing(Qu, u, K, k, counts)
        if swing_quadratic(K, k, k0, fx, fy, fz) > b2:
            return fx, fy, fz, False, lam, fixed
        feasible = np.array([[fx, fy, fz]], np.int64)
    first = feasible[0]
    candidates = _entry_roundings(bx, by, bz, first, K, k, k0, b2, counts)
    if hint[0] >= 0 and not (found and len(feasible) > 0):
        near = np.empty((len(_NEIGHBOURS), 3), np.int64)
        for n in range(len(_NEIGHBOURS)):
            for i in range(3):
                near[n, i] = min(max(hint[i] + _NEIGHBOURS[n, i], 0), counts[i] - 1)
        candidates = np.concatenate((candidates, near))
    best = (first[0], first[1], first[2])
    best_q = quadratic(Qu, first[0] - u[0], first[1] - u[1], first[2] - u[2])
    for group in (feasible, candidates):
        for n in range(len(group)):
            p0, p1, p2 = group[n, 0], group[n, 1], group[n, 2]
            if swing_quadratic(K, k, c_const, p0, p1, p2) <= 0.0:
                qp = quadratic(Qu, p0 - u[0], p1 - u[1], p2 - u[2])
                if qp < best_q:
                    best, best_q = (p0, p1, p2), qp
    r2 = best_q * (1.0 + _SLACK) + 1e-12

    # Every feasible u with q(u) <= r2 has L(u) = q(u) + lam (C(u) - b2) <= r2: enumerate
    # that ellipsoid, u^T M u + 2 m.u + m0 <= 0, which is small for a good multiplier.
    q_lin = np.empty(3)
    for i in range(3):
        q_lin[i] = -(Qu[i, 0] * u[0] + Qu[i, 1] * u[1] + Qu[i, 2] * u[2])
    M = Qu + lam * K
    m = q_lin + lam * k + box_lin
    q_at_u = quadratic(Qu, u[0], u[1], u[2])
    m0 = q_at_u + lam * (k0 - b2) + box_const - r2
    # The answer also lies in q <= r2 and in C <= b2: their ranges cut the ellipsoid's, which
    # reaches far beyond the budget and deep inside it (L is flat across the boundary).
    forms = (M, Qu, K)
    lins = (m, q_lin, k)
    consts = (m0, q_at_u - r2, c_const)
    z_top = counts[2] - 1
    x_lo, x_hi = 0, counts[0] - 1
    for r in range(3):
        ok, lo, hi = x_range(forms[r], lins[r], consts[r], z_top)
        if not ok:
            return best[0], best[1], best[2], True, lam, fixed
        x_lo, x_hi = ceil_at_least(lo, x_lo), floor_at_most(hi, x_hi)
    for x in range(x_lo, x_hi + 1):
        y_lo, y_hi = 0, counts[1] - 1
        for r in range(3):
            ok, lo, hi = y_range(forms[r], lins[r], consts[r], x, z_top)
            if not ok:
                y_lo, y_hi = 1, 0
                break
            y_lo, y_hi = ceil_at_least(lo, y_lo), floor_at_most(hi, y_hi)
        if y_lo <= y_hi:
            best, best_q = _best_on_slice(x, y_lo, y_hi, Qu, u, K, k, c_const, M, m, m0,
                                          z_top, best, best_q)
    return best[0], best[1], best[2], True, lam, fixed


@jit
def _within(points, K, k, c_const):
    """The rows of ``points`` with ``C <= b2`` (``c_const = k0 - b2``)."""
    keep = np.zeros(len(points), np.bool_)
    for n in range(len(points)):
        keep[n] = swing_quadratic(K, k, c_const, points[n, 0], points[n, 1], points[n, 2]) <= 0.0
    return points[keep]


@jit
def _best_on_slice(x, y_lo, y_hi, Qu, u, K, k, c_const, M, m, m0, z_top, best, best_q):
    """The grid point of least ``q`` below ``best_q`` with ``C <= b2`` and in the region
    ``L <= 0`` on the slice ``(x, y_lo..y_hi)``, with its ``q``, or ``best, best_q``. At each
    (x, y) both are intervals in z, and ``q`` a parabola in z: its vertex, rounded and
    clamped."""
    ux, uy, uz = u[0], u[1], u[2]
    dx = x - ux
    for y in range(y_lo, y_hi + 1):
        ok, c_lo, c_hi = _z_interval(K, k, c_const, x, y)
        if not ok:
            continue
        ok, l_lo, l_hi = _z_interval(M, m, m0, x, y)
        if not ok:
            continue
        z_lo = ceil_at_least(max(c_lo, l_lo - 1e-6), 0)
        z_hi = floor_at_most(min(c_hi, l_hi + 1e-6), z_top)
        if z_lo > z_hi:
            continue
        dy = y - uy
        zv = round(uz - (Qu[0, 2] * dx + Qu[1, 2] * dy) / Qu[2, 2])
        z = z_lo if zv < z_lo else z_hi if zv > z_hi else zv
        if swing_quadratic(K, k, c_const, x, y, z) > 0.0:
            continue
        qv = quadratic(Qu, dx, dy, z - uz)
        if qv < best_q:
            best, best_q = (x, y, z), qv
    return best, best_q


@jit
def _z_interval(Q, q, q0, x, y):
    """The z with ``u^T Q u + 2 q.u + q0 <= 0`` at ``u = (x, y, z)``, as (found, lo, hi)."""
    return quadratic_interval(
        Q[2, 2], Q[0, 2] * x + Q[1, 2] * y + q[2],
        Q[0, 0] * x * x + 2.0 * Q[0, 1] * x * y + Q[1, 1] * y * y
        + 2.0 * (q[0] * x + q[1] * y) + q0)


@jit
def _entry_roundings(x0, y0, z0, feasible, K, k, k0, b2, counts):
    """Grid points around where the segment from ``(x0, y0, z0)`` to ``feasible`` enters
    the budget (rows of an (n, 3) array)."""
    p0 = np.array([x0, y0, z0], np.float64)
    d = np.empty(3)
    for i in range(3):
        d[i] = feasible[i] - p0[i]
    a = swing_quadratic(K, np.zeros(3), 0.0, d[0], d[1], d[2])
    b = (K[0, 0] * p0[0] * d[0] + K[1, 1] * p0[1] * d[1] + K[2, 2] * p0[2] * d[2]
         + K[0, 1] * (p0[0] * d[1] + p0[1] * d[0]) + K[0, 2] * (p0[0] * d[2] + p0[2] * d[0])
         + K[1, 2] * (p0[1] * d[2] + p0[2] * d[1]) + k[0] * d[0] + k[1] * d[1] + k[2] * d[2])
    ok, lo, hi = quadratic_interval(a, b, swing_quadratic(K, k, k0, p0[0], p0[1], p0[2]) - b2)
    out = np.empty((8, 3), np.int64)
    if not ok or hi < 0.0 or lo > 1.0:
        return out[:0]
    t = min(max(lo, 0.0), 1.0)
    n = 0
    for fx in (True, False):
        for fy in (True, False):
            for fz in (True, False):
                for i, down in enumerate((fx, fy, fz)):
                    v = p0[i] + t * d[i]
                    r = math.floor(v) if down else math.ceil(v)
                    out[n, i] = min(max(r, 0), counts[i] - 1)
                n += 1
    return out


@jit
def _least_swing(Qu, u, K, k, counts):
    """The grid minimizer of ``C + eps q``: the least predicted swing, the value breaking
    near-ties."""
    eps = _fallback_weight(K, Qu, u, counts)
    # C + eps q = (u - m)^T (K + eps Qu) (u - m) + const; m solves (K + eps Qu) m = eps Qu u* - k.
    M = K + eps * Qu
    rhs = np.empty(3)
    for i in range(3):
        rhs[i] = eps * (Qu[i, 0] * u[0] + Qu[i, 1] * u[1] + Qu[i, 2] * u[2]) - k[i]
    return exact_grid_argmax_one(M, solve3(M, rhs), counts)


@jit
def _fallback_weight(K, Qu, u, counts):
    """``eps`` of the fallback objective ``C + eps q``: ``q`` grows with the squared distance
    from the value's own optimum ``u``, which can lie far outside the grid, so the weight is
    scaled down by that distance; ``eps q`` then stays a tie-breaker on the grid."""
    far = 0.0
    for i in range(3):
        top = counts[i] - 1
        out = max(0.0, -u[i], u[i] - top)
        far += out * out + top * top
    return FALLBACK_VALUE_WEIGHT * (K[0, 0] + K[1, 1] + K[2, 2]) / (
        (Qu[0, 0] + Qu[1, 1] + Qu[2, 2]) * far)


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
        c, B = (np.array(m, float) for m in model.affine_one(state))
        Qu, u = quadratic_from_affine(c, B, terms_array(value.weight_terms), grid.lower,
                                      grid.step)
        K, _, _ = budget_quadratic(c, B, grid.lower, grid.step, omega2)
        # q = (value at the unconstrained optimum) - V, so C + eps q ranks as C - eps V.
        k = int(np.argmin(amp2 - _fallback_weight(K, Qu, u, np.asarray(grid.counts, np.int64))
                           * values))
    idx = np.unravel_index(k, tuple(grid.counts))
    return tuple(int(i) for i in idx), bool(np.any(feasible))
