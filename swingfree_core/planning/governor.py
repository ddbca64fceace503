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

import numba
import numpy as np

from ..defaults import ACTION_LIMIT_M_S2
from ..dynamics.models import PaperModel
from ..dynamics.protocol import Dynamics
from .settle import linearize

__all__ = ['ReferenceGovernor', 'GOVERNOR_HORIZON_S', 'GOVERNED_FRACTION', 'FALLBACK_POINTS']

#: How far ahead the governor predicts [s]: past the first swing peak of a step (half the
#: 0.62 m cable's 1.58 s period). Longer horizons also ask that the loop could stop at the
#: aim within the budget, which held far plans back: from (-20,-20,15) under 15 deg, 2 and
#: 3 s arrived in 9.94 s and in 96 of 100 noisy trials, 0.6 and 1 s in 8.58-8.60 s and in
#: 98-99 (``bench/governor_sweep.py``). Braking is left to the braking horizon (:mod:`.aim`).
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
    model : the planning model, for its load and step (any of them linearizes at hover to
        the paper model's linear pendulum, which the prediction uses)
    budget_deg : the swing budget [deg]; the governor plans for ``GOVERNED_FRACTION`` of it
    horizon_s : prediction horizon [s]
    """

    def __init__(self, weight_terms, model: Dynamics, budget_deg: float,
                 horizon_s: float = GOVERNOR_HORIZON_S) -> None:
        self.level2 = (GOVERNED_FRACTION * math.radians(budget_deg)) ** 2
        self._by_state, self._by_aim, self._swing_rows = _responses(
            tuple(weight_terms), model.load, model.tau, float(horizon_s))

    def fraction_one(self, state, most: float = 1.0) -> float:
        """``kappa`` in [0, ``most``] for one state (10,): the plan aims at ``kappa`` times
        its position relative to the goal (1: at the goal; ``most`` < 1 where other limits,
        the goal horizon, already hold it closer)."""
        if state[0] == 0.0 and state[1] == 0.0 and state[2] == 0.0:
            return 1.0
        return _fraction(self._by_state, self._by_aim, self._swing_rows,
                         np.asarray(state, float), self.level2,
                         float(most), ACTION_LIMIT_M_S2, FALLBACK_POINTS)


@numba.njit(cache=True)
def _fraction(by_state, by_aim, swing_rows, x, level2, most, limit, fallback_points):
    """:meth:`ReferenceGovernor.fraction_one` compiled (the prediction is ~350 rows, which
    numpy took ~80 us a step for, most of it per-call overhead).

    Aimed at ``r = (1 - kappa) p`` the predicted swing of each step is ``alpha + kappa beta``
    (its four components scaled to amplitude) and the actions ``u + kappa w``.
    """
    rows = by_state.shape[0]
    both = np.empty(rows)  # alpha, then u
    moved = np.empty(rows)  # -beta, then -w
    for r in range(rows):
        acc = 0.0
        for j in range(10):
            acc += by_state[r, j] * x[j]
        aim = by_aim[r, 0] * x[0] + by_aim[r, 1] * x[1] + by_aim[r, 2] * x[2]
        both[r] = acc + aim
        moved[r] = aim
    steps = swing_rows // 4
    qa, qb, qc = np.empty(steps), np.empty(steps), np.empty(steps)
    for i in range(steps):  # |alpha + k beta|^2 - level2 = qa k^2 + 2 qb k + qc
        a2 = ab = b2 = 0.0
        for c in range(4 * i, 4 * i + 4):
            a2 += both[c] * both[c]
            ab -= both[c] * moved[c]
            b2 += moved[c] * moved[c]
        qa[i], qb[i], qc[i] = b2, ab, a2 - level2
    low, high, within = 0.0, most, True
    for i in range(steps):
        if qa[i] <= 1e-18:  # a swing the aim does not move (a purely vertical step)
            if qc[i] > 0.0:
                within = False
            continue
        disc = qb[i] * qb[i] - qa[i] * qc[i]
        if disc < 0.0:
            within = False
            continue
        root = math.sqrt(disc)
        low = max(low, (-qb[i] - root) / qa[i])
        high = min(high, (root - qb[i]) / qa[i])
    if within and low <= high:
        below, above = -math.inf, math.inf  # the actions within the limit
        for r in range(swing_rows, rows):
            w = -moved[r]
            if abs(w) > 1e-12:  # an action the aim does not move is left to the grid's bounds
                a, b = (-limit - both[r]) / w, (limit - both[r]) / w
                below, above = max(below, min(a, b)), min(above, max(a, b))
        if max(low, below) <= min(high, above):
            return min(high, above)
        # The limits leave none of the budget's interval: its end nearest to them. The
        # grid's bounds clip the actions, and jumping to the fallback's aim instead made
        # the actions chatter from one step to the next.
        return low if above < low else high
    kappas = np.empty(fallback_points)
    spacing = most / (fallback_points - 1)
    for m in range(fallback_points):
        kappas[m] = most if m == fallback_points - 1 else m * spacing
    peaks = np.full(fallback_points, -math.inf)
    for i in range(steps):  # step by step over every kappa: the inner loop vectorizes
        for m in range(fallback_points):
            kappa = kappas[m]
            peaks[m] = max(peaks[m], kappa * kappa * qa[i] + 2.0 * kappa * qb[i] + qc[i])
    best, best_peak = 0.0, math.inf
    for m in range(fallback_points):
        if peaks[m] < best_peak:
            best, best_peak = kappas[m], peaks[m]
    return best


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
