"""A reference governor: how far toward the goal a budgeted plan may aim.

The greedy policy of a quadratic value is, away from the action limits, a linear feedback
``a = -K (x - r)`` toward wherever it aims (``r``, a position). Aimed at a far goal, it asks
for more than the swing budget allows; the budget then binds step after step, and a plan
that comes in too fast cannot brake within it (it overshoots, or orbits the goal at the
budget's swing). A *reference governor* (after Gilbert and Kolmanovsky) chooses the aim
instead: each step, the largest fraction ``kappa`` of the way to the goal such that the
closed loop, aimed at that point and left alone, would keep its predicted swing within the
budget (and its actions within their limits) over the next :data:`GOVERNOR_HORIZON_S`. So
each change of aim swings the load no more than the budget allows, and the budget itself
binds less often. The horizon covers the first swing of a step, not a whole stop: the
braking is the braking horizon's (:mod:`.aim`).

The prediction is the planning model linearized at hover with the value's own feedback
``K = (B^T W B)^-1 B^T W A`` (the continuous maximizer of ``V(A x + B a)``, ``V = x^T W x``),
over the horizon. Along it the state is affine in ``kappa``, so each step's
swing amplitude is a convex quadratic in ``kappa`` and each action component is linear:
the feasible ``kappa`` form an interval, found exactly from the roots. Where the action
limits leave none of the budget's interval, the end of it nearest to them is taken (the
grid's bounds clip the actions). Where no ``kappa`` keeps the budget (a swing already
beyond it), the one of least predicted swing peak is taken from :data:`FALLBACK_POINTS`
evenly spaced values.

States are relative to the goal (:mod:`..dynamics.state`); metres, seconds, radians.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..defaults import ACTION_LIMIT_M_S2
from ..dynamics.models import PaperModel
from .settle import linearize

__all__ = ['ReferenceGovernor', 'GOVERNOR_HORIZON_S', 'GOVERNED_FRACTION', 'FALLBACK_POINTS']

#: How far ahead the governor predicts [s]: past the first swing peak of a step (half the
#: 0.62 m cable's 1.58 s period). Longer horizons also ask that the loop could stop at the
#: aim within the budget, which held far plans back: from (-20,-20,15) under 15 deg, 2 and
#: 3 s arrived in 10.02 s and in 95 of 100 noisy trials, 0.6 and 1 s in 8.66-8.68 s and in
#: 99 (``bench/governor_sweep.py``). Braking is left to the braking horizon (:mod:`.aim`).
GOVERNOR_HORIZON_S = 1.0
#: The share of the swing budget the governor plans for. The rest absorbs what the linear
#: prediction misses (the grid, the action limits, another simulator): at 1.0 the pendulum
#: model swung 8.07 deg under an 8 deg budget from (-2,-2,1), at 0.93 7.76 deg.
GOVERNED_FRACTION = 0.93
#: Evenly spaced ``kappa`` tried where none keeps the budget (17 made the aim, and the
#: actions, jump between neighbouring points from one step to the next).
FALLBACK_POINTS = 129


class ReferenceGovernor:
    """The largest safe fraction of the way to the goal, for one value, planning model and
    budget.

    Parameters
    ----------
    weight_terms : the value's quadratic form ``V = sum w s_i s_j`` as ``(i, j, w)``
    model : the planning model (linearized at hover)
    budget_deg : the swing budget [deg]; the governor plans for ``GOVERNED_FRACTION`` of it
    horizon_s : prediction horizon [s]
    """

    def __init__(self, weight_terms, model: PaperModel, budget_deg: float,
                 horizon_s: float = GOVERNOR_HORIZON_S) -> None:
        self.level2 = (GOVERNED_FRACTION * math.radians(budget_deg)) ** 2
        self._by_state, self._by_aim, self._swing_rows = _responses(
            tuple(weight_terms), model.load, model.tau, float(horizon_s))

    def fraction_one(self, state, most: float = 1.0) -> float:
        """``kappa`` in [0, ``most``] for one state (10,): the plan aims at ``kappa`` times
        its position relative to the goal (1: at the goal; ``most`` < 1 where other limits,
        the goal horizon, already hold it closer)."""
        x = np.asarray(state, float)
        p = x[:3]
        if not p.any():
            return 1.0
        # Aimed at r = (1 - kappa) p, the predicted swing is alpha + kappa beta (each step's
        # four components scaled to amplitude) and the actions u + kappa w.
        by_aim = self._by_aim @ p
        both = self._by_state @ x + by_aim
        n = self._swing_rows
        alpha, beta = both[:n].reshape(-1, 4), -by_aim[:n].reshape(-1, 4)
        qa = np.einsum('ij,ij->i', beta, beta)
        qb = np.einsum('ij,ij->i', alpha, beta)
        qc = np.einsum('ij,ij->i', alpha, alpha) - self.level2
        interval = _within_budget(qa, qb, qc, most)
        if interval is not None:
            low, high = interval
            below, above = _within_limits(both[n:], -by_aim[n:])
            if max(low, below) <= min(high, above):
                return min(high, above)
            # The limits leave none of the budget's interval: its end nearest to them. The
            # grid's bounds clip the actions, and jumping to the fallback's aim instead made
            # the actions chatter from one step to the next.
            return low if above < low else high
        kappas = np.linspace(0.0, most, FALLBACK_POINTS)
        # |alpha + k beta|^2 = qc + level2 + 2 k qb + k^2 qa, for every k at once
        peaks = np.max(np.outer(kappas * kappas, qa) + np.outer(2.0 * kappas, qb) + qc, axis=1)
        return float(kappas[int(np.argmin(peaks))])


def _within_budget(qa: np.ndarray, qb: np.ndarray, qc: np.ndarray, most: float
                   ) -> tuple[float, float] | None:
    """The interval of ``kappa`` in [0, ``most``] with ``qa kappa^2 + 2 qb kappa + qc <= 0``
    at every step (``qa >= 0``), or None where there is none."""
    flat = qa <= 1e-18  # a swing the aim does not move (a purely vertical step)
    if flat.any():
        if np.any(qc[flat] > 0.0):
            return None
        qa, qb, qc = qa[~flat], qb[~flat], qc[~flat]
        if not len(qa):
            return 0.0, most
    disc = qb * qb - qa * qc
    if disc.min() < 0.0:
        return None
    root = np.sqrt(disc)
    lo, hi = max(0.0, float(((-qb - root) / qa).max())), min(most, float(((root - qb) / qa).min()))
    return (lo, hi) if lo <= hi else None


def _within_limits(u: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """The ``kappa`` with every ``|u_i + kappa w_i|`` within the action limit, as an interval
    (empty where its ends cross); an action the aim does not move (``w_i`` = 0) is left to
    the grid's bounds."""
    lim = ACTION_LIMIT_M_S2
    moved = np.abs(w) > 1e-12
    if not moved.all():
        u, w = u[moved], w[moved]
    a, b = (-lim - u) / w, (lim - u) / w
    return float(np.minimum(a, b).max()), float(np.maximum(a, b).min())


@functools.lru_cache(maxsize=32)
def _responses(weight_terms: tuple, load, tau: float, horizon_s: float):
    """The closed loop's swing (scaled to amplitude) after each step of the horizon, then its
    action at each step, as linear maps of the start state (10,) and of the aim (3,):
    ``(rows, 10)``, ``(rows, 3)``, and how many of the rows are swing."""
    model = PaperModel(load, tau)
    A, B = linearize(model)
    W = np.zeros((10, 10))
    for i, j, w in weight_terms:
        W[i, j] += w
    W = 0.5 * (W + W.T)
    K = np.linalg.solve(B.T @ W @ B, B.T @ W @ A)
    closed = A - B @ K
    drive = K[:, :3]  # a = -K x + K[:, :3] r for an aim r
    omega = math.sqrt(load.gravity / load.cable_length)
    scale = np.diag([1.0, 1.0, 1.0 / omega, 1.0 / omega])
    phi, gamma = np.eye(10), np.zeros((10, 3))
    swing_x, swing_r, action_x, action_r = [], [], [], []
    for _ in range(int(round(horizon_s / tau))):
        action_x.append(-K @ phi)
        action_r.append(drive - K @ gamma)
        phi, gamma = closed @ phi, closed @ gamma + B @ drive
        swing_x.append(scale @ phi[6:10])
        swing_r.append(scale @ gamma[6:10])
    return (np.concatenate(swing_x + action_x), np.concatenate(swing_r + action_r),
            4 * len(swing_x))
