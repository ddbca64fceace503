"""The layout of the minimum-time approach's cone programs (:mod:`.min_time_axis`): the
knots of the piecewise linear actions, the interpolation from the knot actions to every
step's, and the objective, which are the same for every program of as many steps and
states whatever its start and transitions, so each is made once (:func:`layout`).

Steps in units of the planning model's; actions in m/s^2.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

__all__ = ['KNOT_STEPS', 'JERK_WEIGHT', 'TIE_BREAK', 'Layout', 'knot_layout', 'interpolation',
           'layout']

#: Steps between the knots of the action [steps of the planning model].
KNOT_STEPS = 10
#: The weight of the squared change of the action from one step to the next, against the
#: squared action [1]. With it, and the reference's slack steps (:mod:`.min_time`), the
#: reference brakes smoothly at its end instead of in a last jolt: over ten plans on the
#: pendulum model (five starts, 6 and 10 deg) the largest residual swing fell from 0.56 to
#: 0.33 deg, and the largest change of action within a step from 2.9 to 1.9 m/s^2, for 0.1 s
#: more (``docs/method.md``).
JERK_WEIGHT = 100.0
#: The weight of the effort against the amplitude [rad] in the least-amplitude program: a
#: trace that breaks the ties between flights of the same amplitude (with none, some of
#: these programs ended short of the solver's full accuracy).
TIE_BREAK = 1e-12


def knot_layout(steps: int, knot_steps: int = KNOT_STEPS) -> np.ndarray:
    """The knots' step indices ``t_0 = 0 < t_1 < ... < t_K = steps``: ``knot_steps`` apart
    from the end, the first block the remainder (1 to ``knot_steps`` steps)."""
    blocks = -(-steps // knot_steps)
    return np.r_[0, steps - knot_steps * np.arange(blocks - 1, -1, -1)]


def interpolation(knots: np.ndarray) -> sp.csr_matrix:
    """The matrix (steps, K + 1) that takes the knot actions to every step's action: step
    ``i`` of block ``j`` is ``(1 - s) u_j + s u_{j+1}``, ``s`` its share of the block."""
    return _interpolation(*_blocks(knots), len(knots))


def _interpolation(block: np.ndarray, share: np.ndarray, nu: int) -> sp.csr_matrix:
    """:func:`interpolation` of the steps' blocks and shares (:func:`_blocks`), ``nu`` knots."""
    return sp.csr_matrix((np.c_[1.0 - share, share].ravel(), np.c_[block, block + 1].ravel(),
                          np.arange(0, 2 * len(block) + 1, 2)), shape=(len(block), nu))


def _blocks(knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per step, its block (the knot before it) and its share [0, 1) of the way to the next."""
    i = np.arange(int(knots[-1]))
    block = np.searchsorted(knots, i, side='right') - 1
    return block, (i - knots[block]) / (knots[block + 1] - knots[block])


@dataclass(frozen=True)
class Layout:
    """What a program of ``steps`` steps shares with every other of as many steps and as
    many states, whatever its start and transitions."""

    knots: np.ndarray
    nx: int  # the unknown knot states (knots 1..K), then the nu knot actions (0..K)
    nu: int
    x_cols: np.ndarray  # per step, the columns of its block's first knot state
    u_cols: np.ndarray  # per step, the columns of its block's two knot actions
    known: np.ndarray  # per step, whether its block starts at x0 (no state columns)
    T: sp.csr_matrix  # knot actions to every step's action
    P: sp.csc_matrix  # the objective's upper triangle
    P_least: sp.csc_matrix  # the least-amplitude program's: P as a tie-break, then a zero


@functools.lru_cache(maxsize=4096)
def layout(steps: int, n: int, knot_steps: int) -> Layout:
    """The layout of a program of ``steps`` steps and ``n`` states, made once: a search
    probes the same numbers of steps from plan to plan, and a node lays out every length
    within its reach before it serves (:func:`.min_time_axis.warm_up`). Built from index
    arrays rather than sparse algebra: 0.35 of the time (1.1 against 3.2 ms,
    ``docs/benchmarks.md``)."""
    knots = knot_layout(steps, knot_steps)
    blocks = len(knots) - 1
    nx, nu = n * blocks, blocks + 1
    # Per step k, the columns its map takes: the block's first knot state (none for the
    # first block: x0 is known) and its two knot actions.
    block, share = _blocks(knots)
    x_cols = n * (block - 1)[:, None] + np.arange(n)
    u_cols = nx + np.c_[block, block + 1]
    T = _interpolation(block, share, nu)
    P = _objective(block, share, nu, nx)
    known = block == 0
    # The amplitude is the least-amplitude program's last variable; its objective is linear.
    P_least = sp.csc_matrix((TIE_BREAK * P.data, P.indices, np.r_[P.indptr, P.indptr[-1]]),
                            shape=(nx + nu + 1, nx + nu + 1))
    for array in (knots, x_cols, u_cols, known, T.data, P.data, P_least.data):
        array.flags.writeable = False
    return Layout(knots, nx, nu, x_cols, u_cols, known, T, P, P_least)


def _objective(block: np.ndarray, share: np.ndarray, nu: int, nx: int) -> sp.csc_matrix:
    """The objective's upper triangle over ``(nx knot states, nu knot actions)``, from the
    steps' blocks and shares (:func:`_blocks`): effort plus :data:`JERK_WEIGHT` times the
    squared change of every step's action from the last (from and back to zero at either
    end), ``T' F T`` for the interpolation ``T`` (:func:`interpolation`) and ``F``
    tridiagonal (``1 + 2 w`` on the diagonal, ``-w`` beside it); the knot states cost
    nothing. Steps touch neighbouring knots only, so it
    is a band: ``band[c, d]`` is the entry ``(c - d, c)``, ``d`` = 0, 1, 2."""
    w = JERK_WEIGHT
    columns = np.c_[block, block + 1]  # (steps, 2): each step's two knot actions
    weights = np.c_[1.0 - share, share]
    # (1 + 2w) t_k t_k' for every step, -w (t_k t_{k+1}' + t_{k+1} t_k') for neighbours;
    # only the entries on or above the diagonal are summed.
    pairs = [(columns, columns, weights, weights, 1.0 + 2.0 * w),
             (columns[:-1], columns[1:], weights[:-1], weights[1:], -w),
             (columns[1:], columns[:-1], weights[1:], weights[:-1], -w)]
    band = np.zeros(3 * nu)
    for r, c, wr, wc, scale in pairs:
        rows, cols = np.repeat(r, 2, axis=1).ravel(), np.tile(c, 2).ravel()
        vals = scale * (np.repeat(wr, 2, axis=1) * np.tile(wc, 2)).ravel()
        upper = rows <= cols
        band += np.bincount(3 * cols[upper] + cols[upper] - rows[upper],
                            weights=vals[upper], minlength=3 * nu)
    bands = band.reshape(nu, 3)
    # Column c holds rows c - 2 .. c (those that exist), in order.
    col = np.repeat(np.arange(nu), 3)
    depth = np.tile([2, 1, 0], nu)
    keep = col - depth >= 0
    data = bands[col[keep], depth[keep]]
    indptr = np.r_[np.zeros(nx, np.int64), np.r_[0, np.cumsum(np.minimum(np.arange(nu), 2) + 1)]]
    return sp.csc_matrix((data, nx + (col - depth)[keep], indptr), shape=(nx + nu, nx + nu))
