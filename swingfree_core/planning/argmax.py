"""The greedy rule's maximization ``argmax_{a in A} psi . F(P(s, a))`` over an action grid.

Two interchangeable solvers with one signature ``(states (N, 10)) -> indices (N, 3)``:

* :func:`exact_grid_argmax`, for a model whose next state is affine in the action,
  ``P(s, a) = c(s) + B(s) a``. Then ``psi . F(P(s, a))`` is a quadratic in ``a`` that is
  concave when psi < 0, ``f(a) = f(a*) - (a - a*)^T Q (a - a*)``, and the best grid point
  is found without enumerating the grid:

  1. A feasible grid point ``a0`` (``a*`` rounded and clamped; z chosen optimally given x, y)
     bounds the optimum ``a_g``: ``q(a_g) <= q(a0) = r^2`` with ``q(a) = (a-a*)^T Q (a-a*)``.
  2. So ``a_g`` lies in the ellipsoid ``q <= r^2``. Its x-extent gives the candidate x
     values; for each x, the ellipse slice gives the candidate y values exactly.
  3. For fixed (x, y), ``q`` is a 1-D convex quadratic in z, whose best grid value is the
     clamped rounding of the conditional minimizer.
  4. The candidate with the smallest ``q`` is the exact grid maximizer (ties aside).

* :func:`brute_force_argmax`, the reference: steps the model for every action of the grid,
  in chunks of bounded memory, and keeps the best.
"""

from __future__ import annotations

import numpy as np

from ..dynamics.protocol import Dynamics
from ..errors import ConfigError
from .actions import ActionGrid
from .coupled_value import CoupledValue
from .value import PsiBatch, ValueFunction

__all__ = ['affine_decomposition', 'exact_grid_argmax', 'brute_force_argmax', 'quadratic_form']

# Relative slack on the ellipsoid radius so the feasible bound point itself is never lost to
# rounding; it can only add candidates, never remove the optimum.
_RADIUS_SLACK = 1e-9


def affine_decomposition(model, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``c`` (N, 10) and ``B`` (N, 10, 3) with ``model.step(s, a) == c + B @ a``.

    Read off the model itself (three unit actions), so it holds for any model with
    ``is_affine``; the formulas live in the model only.
    """
    if not getattr(model, 'is_affine', False):
        raise ConfigError(f'{type(model).__name__} is not affine in the action')
    s = np.asarray(states, float)
    c = model.step(s, np.zeros(3))
    cols = [model.step(s, e) - c for e in np.eye(3)]
    return c, np.stack(cols, axis=-1)


def quadratic_form(value, c: np.ndarray, B: np.ndarray):
    """``Q`` (N, 3, 3) and ``a*`` (N, 3) with ``V(c + B a) = const - (a-a*)^T Q (a-a*)``.

    ``Q`` is positive definite when the value's quadratic form is negative definite (the p and
    v blocks of ``B`` have full rank). ``value`` holds one quadratic form for all states or one
    per state (:class:`PsiBatch`): the paper's diagonal ``component_weights`` (10,) or (N, 10),
    or a full ``weight_matrix`` (10, 10).
    """
    if hasattr(value, 'component_weights'):
        w = np.broadcast_to(value.component_weights, c.shape)
        H = np.einsum('nji,nj,njk->nik', B, w, B)
        g = np.einsum('nji,nj,nj->ni', B, w, c)
    else:
        W = value.weight_matrix
        WB = np.einsum('jk,nkl->njl', W, B)
        H = np.einsum('nji,njl->nil', B, WB)
        g = np.einsum('nji,nj->ni', WB, c)
    Q = -H
    a_star = np.linalg.solve(Q, g[..., None])[..., 0]
    return Q, a_star


def _conditional_z(uz_star, Qu, dx, dy, z_lo, z_hi):
    """Best grid index in z for fixed x, y offsets ``dx``, ``dy`` from the optimum (index units).
    """
    dz = -(Qu[..., 2, 0] * dx + Qu[..., 2, 1] * dy) / Qu[..., 2, 2]
    return np.clip(np.round(uz_star + dz), z_lo, z_hi)


def _q(Qu, dx, dy, dz):
    return (Qu[..., 0, 0] * dx * dx + Qu[..., 1, 1] * dy * dy + Qu[..., 2, 2] * dz * dz
            + 2.0 * (Qu[..., 0, 1] * dx * dy + Qu[..., 0, 2] * dx * dz + Qu[..., 1, 2] * dy * dz))


def _fix_dominated_axes(Qu, u, lo, hi, passes: int = 3):
    """Shrink the index box ``[lo, hi]`` (N, 3) to a bound wherever that bound provably wins.

    With ``g(u) = Qu (u - u*)``, moving one step down along axis j changes ``q`` by
    ``Qu_jj - 2 g_j(u)``. If ``g_j > Qu_jj / 2`` everywhere in the box, every point with
    ``u_j > lo_j`` is beaten by its neighbour below, so the optimum has ``u_j = lo_j`` (and
    symmetrically for the upper bound). This settles the axes along which the unconstrained
    optimum lies far outside the grid, where the ellipsoid of step 2 would be huge.
    """
    offset = np.einsum('nij,nj->ni', Qu, u)
    for _ in range(passes):
        for j in range(3):
            q_row = Qu[:, j, :]
            g_min = np.sum(np.minimum(q_row * lo, q_row * hi), axis=1) - offset[:, j]
            g_max = np.sum(np.maximum(q_row * lo, q_row * hi), axis=1) - offset[:, j]
            half = 0.5 * Qu[:, j, j]
            down, up = g_min > half, g_max < -half
            hi[down, j] = lo[down, j]
            lo[up, j] = hi[up, j]
    return lo, hi


def _condition_on_fixed_axis(Qu, u, lo, hi, axis: int):
    """Where an axis has one admissible value, fold it into the problem of the other two.

    With ``d_axis`` fixed, ``q`` is a 2-D quadratic in the other offsets whose minimizer moves
    by ``-Q_ff^-1 Q_f,axis d_axis``; ``q`` changes by a constant, so the argmin is unchanged.
    Without this, the search would use the 3-D ellipsoid's projection, which ignores that the
    axis is pinned and can be far larger (the 2D configuration pins a_z = 0, and a far-away
    optimum pins an axis to a bound).
    """
    fixed = lo[:, axis] == hi[:, axis]
    if not np.any(fixed):
        return Qu, u
    free = [k for k in range(3) if k != axis]
    Qu, u = Qu.copy(), u.copy()
    d = lo[fixed, axis] - u[fixed, axis]
    q_ff = Qu[fixed][:, free][:, :, free]
    shift = np.linalg.solve(q_ff, (Qu[fixed][:, free, axis] * d[:, None])[..., None])[..., 0]
    rows = np.flatnonzero(fixed)
    for n, k in enumerate(free):
        u[rows, k] -= shift[:, n]
        Qu[rows, k, axis] = 0.0
        Qu[rows, axis, k] = 0.0
    u[rows, axis] = lo[rows, axis]
    return Qu, u


def exact_grid_argmax(value: ValueFunction | CoupledValue | PsiBatch, grid: ActionGrid,
                      model: Dynamics, states: np.ndarray) -> np.ndarray:
    """Exact grid maximizer of ``V(model.step(s, a))``; grid indices, shape (N, 3), int64."""
    c, B = affine_decomposition(model, np.atleast_2d(states))
    Q, a_star = quadratic_form(value, c, B)
    step = grid.step
    # Work in grid-index units: u = (a - min) / step, so grid points are integers.
    Qu = Q * step * step
    u = (a_star - grid.lower) / step
    lo = np.zeros_like(u)
    hi = np.broadcast_to(grid.counts - 1.0, u.shape).copy()
    lo, hi = _fix_dominated_axes(Qu, u, lo, hi)
    for axis in (2, 1):
        Qu, u = _condition_on_fixed_axis(Qu, u, lo, hi, axis)
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]

    x0 = np.clip(np.round(ux), lo[:, 0], hi[:, 0])
    y0 = np.clip(np.round(uy), lo[:, 1], hi[:, 1])
    z0 = _conditional_z(uz, Qu, x0 - ux, y0 - uy, lo[:, 2], hi[:, 2])
    r2 = _q(Qu, x0 - ux, y0 - uy, z0 - uz) * (1.0 + _RADIUS_SLACK) + 1e-12

    Qinv = np.linalg.inv(Qu)
    half_x = np.sqrt(r2 * Qinv[:, 0, 0])
    x_lo = np.maximum(np.ceil(ux - half_x), lo[:, 0])
    x_hi = np.minimum(np.floor(ux + half_x), hi[:, 0])
    kx = int(np.max(x_hi - x_lo)) + 1
    X = x_lo[:, None] + np.arange(kx)                                     # (N, kx)
    x_ok = X <= x_hi[:, None]
    dx = X - ux[:, None]

    # Slice of the ellipsoid at fixed x: centre and half-width of its y-extent.
    Sinv = np.linalg.inv(Qu[:, 1:, 1:])
    w0 = -dx[..., None] * np.einsum('nij,nj->ni', Sinv, Qu[:, 1:, 0])[:, None, :]
    rho = np.maximum(r2[:, None] - dx * dx / Qinv[:, 0, 0][:, None], 0.0)
    half_y = np.sqrt(rho * Sinv[:, 0, 0][:, None])
    cy = uy[:, None] + w0[..., 0]
    y_lo = np.maximum(np.ceil(cy - half_y), lo[:, 1][:, None])
    y_hi = np.minimum(np.floor(cy + half_y), hi[:, 1][:, None])
    ky = int(np.max(np.where(x_ok, y_hi - y_lo, 0))) + 1
    Y = y_lo[..., None] + np.arange(max(ky, 1))                           # (N, kx, ky)
    ok = x_ok[..., None] & (Y <= y_hi[..., None])

    Qb = Qu[:, None, None]
    dxb = np.broadcast_to(dx[..., None], Y.shape)
    dy = Y - uy[:, None, None]
    Z = _conditional_z(uz[:, None, None], Qb, dxb, dy, lo[:, None, None, 2], hi[:, None, None, 2])
    q = np.where(ok, _q(Qb, dxb, dy, Z - uz[:, None, None]), np.inf)
    best = np.argmin(q.reshape(len(q), -1), axis=1)
    i, j = np.unravel_index(best, q.shape[1:])
    n = np.arange(len(q))
    idx = np.stack([X[n, i], Y[n, i, j], Z[n, i, j]], axis=-1)
    return idx.astype(np.int64)


def brute_force_argmax(value: ValueFunction | CoupledValue | PsiBatch, grid: ActionGrid,
                       model: Dynamics, states: np.ndarray, chunk_size: int = 1 << 16
                       ) -> np.ndarray:
    """Reference maximizer: every grid action stepped through ``model``; indices (N, 3).

    Works through (states x actions) blocks of at most ``chunk_size`` pairs, so memory stays
    at about ``chunk_size * 10 * 8 * 4`` bytes whatever the grid size. Ties go to the first
    action in C order.
    """
    states = np.atleast_2d(np.asarray(states, float))
    n = len(states)
    best_val = np.full(n, -np.inf)
    best_flat = np.zeros(n, dtype=np.int64)
    offset = 0
    for actions in grid.chunks(chunk_size):
        block = max(1, chunk_size // len(actions))
        for lo in range(0, n, block):
            rows = np.arange(lo, min(lo + block, n))
            v = value.take(rows) if isinstance(value, PsiBatch) else value
            vals = v(model.step(states[rows, None, :], actions[None, :, :]))  # (b, actions)
            k = np.argmax(vals, axis=1)
            top = vals[np.arange(len(rows)), k]
            better = top > best_val[rows]
            best_val[rows[better]] = top[better]
            best_flat[rows[better]] = offset + k[better]
        offset += len(actions)
    return np.stack(np.unravel_index(best_flat, tuple(grid.counts)), axis=-1).astype(np.int64)
