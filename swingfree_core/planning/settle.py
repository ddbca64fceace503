"""The terminal settle: the last stretch of a greedy plan flown by a finite-horizon LQR.

Near the goal the greedy action is coarse: the fine grid's 0.05 m/s^2 step is itself a
0.29 deg equilibrium swing, and a stationary value approaches the goal only exponentially.
A greedy plan therefore meets the arrival rule with centimetres of offset and up to 1 deg of
swing left, which the hold that follows turns into ~1 deg of residual swing
(``docs/results.md``). Driving the grid greedy to a tighter rule takes 2-3 s more.

The settle hands over once the state is *near* (:class:`TerminalSettle`): the backward
Riccati recursion on the planning model linearized at the goal (the DP baseline's, with a
heavier swing weight, :data:`SETTLE_COST`) gives a time-varying feedback ``a_k = -K_k x_k``
that ends at rest at the goal with no swing after ``duration_s``; its actions are
continuous, clipped to the action limits. The
plan ends when the settle does, if the arrival rule holds then; if it does not (another
model, noise), the greedy policy goes on at the goal until it does, and a knock on the way
hands back to the greedy law, which settles anew once near (:class:`.settle_run.SettleRun`).

It hands over only where the settle, as the linearized planning model predicts it, stays
within :data:`ACTION_SHARE` of the action limits (a clipped LQR no longer ends at rest; the
rest of them is for what the prediction misses) and its predicted swing
amplitude within the swing budget, so the budget holds through the settle on that model.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np

from ..defaults import ACTION_LIMIT_M_S2, MAX_MIN_TIME_S, MAX_SETTLE_S
from ..dynamics.models import PaperModel
from ..errors import ConfigError

__all__ = ['DPCost', 'SETTLE_COST', 'EXTENSION_S', 'ACTION_SHARE', 'RESTART_SWING_SHARE',
           'KNOCK_SLACK_DEG', 'SettleResponse', 'TerminalSettle', 'check_settle', 'linearize',
           'lqr_gains', 'settle_action']


@dataclass(frozen=True)
class DPCost:
    """Quadratic stage cost of the finite-horizon LQR (after Palunko et al. 2012).

    ``sum_k  w_swing |eta|^2 + w_rate |eta_dot|^2 + w_speed |v|^2 + w_accel |a|^2`` over the
    horizon, plus a terminal cost ``w_terminal |x_N|^2`` on the whole state that stands for
    the terminal constraint "at the goal, at rest, no swing" (it is 1e6 times the stage
    weights). Units: rad, rad/s, m/s, m/s^2.
    """

    w_swing: float = 50.0
    w_rate: float = 5.0
    w_speed: float = 0.1
    w_accel: float = 1.0
    w_terminal: float = 1e6


def check_settle(settle_s: float, min_time_s: float = 0.0) -> None:
    """Raise :class:`ConfigError` for a settle [s] or a minimum-time approach [s] out of
    range, or a minimum-time approach without a settle (its LQR tracks the reference)."""
    if not (math.isfinite(settle_s) and 0.0 <= settle_s <= MAX_SETTLE_S):
        raise ConfigError(f'settle_s must be a number in [0, {MAX_SETTLE_S:g}] s (0: none), '
                          f'got {settle_s!r}')
    if not (math.isfinite(min_time_s) and 0.0 <= min_time_s <= MAX_MIN_TIME_S):
        raise ConfigError(f'min_time_s must be a number in [0, {MAX_MIN_TIME_S:g}] s (0: '
                          f'none), got {min_time_s!r}')
    if min_time_s > 0.0 and settle_s <= 0.0:
        raise ConfigError('min_time_s needs a terminal settle (settle_s > 0): its LQR '
                          'tracks the minimum-time reference')


def linearize(model: PaperModel) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (10, 10) and ``B`` (10, 3) of the model about hover at the goal (exact for B)."""
    zero = np.zeros(10)
    base = model.step(zero, np.zeros(3))
    eps = 1e-6
    A = np.stack([(model.step(zero + eps * e, np.zeros(3)) - base) / eps
                  for e in np.eye(10)], axis=-1)
    B = np.stack([model.step(zero, e) - base for e in np.eye(3)], axis=-1)
    return A, B


def lqr_gains(duration: float, model: PaperModel | None = None, cost: DPCost = DPCost()
              ) -> np.ndarray:
    """Gains ``K_k`` (steps, 3, 10) of the finite-horizon LQR over ``duration`` [s]: the
    backward Riccati recursion, the exact DP for linear dynamics and quadratic cost."""
    model = model or PaperModel()
    A, B = linearize(model)
    steps = int(round(duration / model.tau))
    Q = np.diag([0.0] * 3 + [cost.w_speed] * 3 + [cost.w_swing] * 2 + [cost.w_rate] * 2)
    R = cost.w_accel * np.eye(3)
    P = cost.w_terminal * np.eye(10)
    gains = np.empty((steps, 3, 10))
    for k in reversed(range(steps)):
        K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        gains[k] = K
        P = Q + A.T @ P @ (A - B @ K)
        P = 0.5 * (P + P.T)
    return gains


#: The settle's cost: the DP baseline's with 100 times its swing and rate weights and 10 times its
#: terminal weight (which keeps the terminal state the one that counts). With the
#: baseline's own, the settle swung the load up to the budget from [-1,1]^3 (4.4 deg mean
#: against the greedy's 3.0; ``docs/method.md``).
SETTLE_COST = DPCost(w_swing=5000.0, w_rate=500.0, w_terminal=1e7)
#: How much longer than ``settle_s`` a settle may be [s]. Every duration in between is tried,
#: a step apart; from (-2,-2,1) under 10 deg the plan then arrives in 3.68 s, against 3.80 s
#: when the durations were 0.4 s apart (``docs/method.md``).
EXTENSION_S = 2.0
#: The share of the action limits a settle is planned for. The rest is for what the
#: linearized prediction misses: the shortest settle within the full limits ends with its
#: last actions clipped on another model, and from (-2,-2,1) under 8 deg it left 0.34 deg of
#: swing on the pendulum model (0.06 deg at 0.8; ``bench/settle_sweep.py``).
ACTION_SHARE = 0.8
#: After a knock ended a settle, a new one starts only once the greedy law has damped the
#: swing amplitude to this share of the swing cap. On a plant that lags the prediction (the
#: MuJoCo quadrotor's cascade) a settle that starts at once is knocked off again and again:
#: with every duration to choose from one nearly always fits, and the load kept swinging at
#: 10-12 deg (``bench/coupled_closed_loop.py``, ``docs/method.md``).
RESTART_SWING_SHARE = 0.3
#: How far beyond the swing cap [deg] the predicted rest of a settle (or a minimum-time
#: reference) may swing before a knock ends it: off the planning model the prediction
#: drifts a little (:func:`.tracked_flight.knocked`).
KNOCK_SLACK_DEG = 1.0


@dataclass(frozen=True)
class SettleResponse:
    """The settle's LQR and its response on the linearized planning model, where it is
    linear in the state its remaining steps start from.

    Attributes
    ----------
    gains : (steps, 3, 10) ``a_k = -K_k x_k``
    action_tails : for each step ``k``, (steps - k, 3, 10): the actions ``a_j = G_kj x_k``
        of steps ``j >= k`` (unclipped)
    swing_tails : for each ``k``, (steps - k, 4, 10): the swing ``(eta, eta_dot / omega)``
        after each of those steps, whose norm is the free-pendulum amplitude [rad]
    tail_rows : (steps * (steps + 1) / 2, 7, 10), every tail's action rows, then swing rows,
        one after the other (tail ``k`` starts at row ``tail_offsets[k]``), for the compiled
        search of :meth:`shortest_start`
    omega2 : the load's ``g / L`` [1/s^2]
    swing_tail_columns : (steps, 10), per tail ``k`` and state component ``c``, the largest
        norm of column ``c`` of its swing rows, so ``swing_tail_columns[k] @ |x|`` bounds the
        swing [rad] any row of tail ``k`` takes from ``x`` (the knock check's first test)
    """

    gains: np.ndarray
    action_tails: tuple
    swing_tails: tuple
    tail_rows: np.ndarray
    tail_offsets: np.ndarray
    omega2: float
    swing_tail_columns: np.ndarray

    @classmethod
    def of(cls, duration: float, model: PaperModel, cost: DPCost = DPCost()
           ) -> 'SettleResponse':
        A, B = linearize(model)
        gains = lqr_gains(duration, model, cost)
        omega = math.sqrt(model.load.gravity / model.load.cable_length)
        scale = np.diag([1.0, 1.0, 1.0 / omega, 1.0 / omega])
        closed = [A - B @ K for K in gains]
        n = len(gains)
        offsets = np.cumsum([0] + [n - k for k in range(n)])
        # Filled in place: the table is the response's bulk (101 MB for 12 s), and building
        # it from lists would hold it twice.
        rows = np.empty((offsets[-1], 7, 10))
        for k in range(n):
            phi = np.eye(10)
            for r, j in enumerate(range(k, n), start=offsets[k]):
                rows[r, :3] = -gains[j] @ phi
                phi = closed[j] @ phi
                rows[r, 3:] = scale @ phi[6:10]
        tails = [slice(offsets[k], offsets[k + 1]) for k in range(n)]
        # Made here, with the table (45 ms for 12 s), not in the tick that first needs it.
        columns = np.sqrt(np.einsum('rij,rij->rj', rows[:, 3:], rows[:, 3:]))
        return cls(gains, tuple(rows[t, :3] for t in tails), tuple(rows[t, 3:] for t in tails),
                   rows, offsets, omega * omega,
                   np.maximum.reduceat(columns, offsets[:-1], axis=0))

    def swing_peak(self, state, k: int = 0) -> float:
        """Largest swing amplitude [rad] of the settle from ``state`` at its step ``k`` on."""
        return float(np.max(np.linalg.norm(self.swing_tails[k] @ np.asarray(state, float),
                                           axis=1)))

    def peaks(self, state, k: int = 0) -> tuple[float, float]:
        """Largest action component [m/s^2] and largest swing amplitude [rad] of the settle
        from ``state`` (10,) at its step ``k`` on, on the linearized planning model."""
        x = np.asarray(state, float)
        return float(np.max(np.abs(self.action_tails[k] @ x))), self.swing_peak(x, k)

    def shortest_start(self, state, shortest_steps: int, swing_rad: float) -> int | None:
        """The step ``k`` of the latest start (the shortest settle, at least
        ``shortest_steps`` long) whose settle from ``state`` (10,) keeps every action
        component within :data:`ACTION_SHARE` of the action limits and the swing amplitude
        within ``swing_rad`` [rad], as :meth:`peaks` predicts them; None where none does."""
        k = _shortest_start(self.tail_rows, self.tail_offsets, np.asarray(state, float),
                            len(self.gains) - shortest_steps, ACTION_SHARE * ACTION_LIMIT_M_S2,
                            swing_rad)
        return None if k < 0 else int(k)


@dataclass(frozen=True)
class TerminalSettle:
    """When a plan hands over to the settle, and for how long it lasts.

    Near: within ``radius_m`` [m] of the goal and slower than ``speed_m_s`` [m/s], and a
    settle from there, as the linearized planning model predicts it, stays within
    :data:`ACTION_SHARE` of the action limits and within the swing budget (or ``swing_deg``
    [deg] where there is none). The settle lasts ``duration_s`` [s] where that one is within
    them, else the shortest, a step longer at a time up to ``duration_s + EXTENSION_S``, that
    is: further out a short settle would need more than the actions or the budget allow, and
    waiting for the greedy law to come closer is slower. States are relative to the goal
    (:mod:`..dynamics.state`).

    A settle of ``n`` steps is the last ``n`` steps of the longest one (a finite-horizon
    LQR's gains depend only on the time to go), so one :class:`SettleResponse` serves all:
    a settle starts at step ``len(gains) - n`` of it.

    The defaults come from sweeps (``docs/method.md``, "The terminal settle").
    """

    duration_s: float
    radius_m: float = 1.75
    speed_m_s: float = 3.0
    swing_deg: float = 10.0
    cost: DPCost = SETTLE_COST
    #: The longest minimum-time approach [s] (:mod:`.min_time`): where the goal can be
    #: reached at rest within it under the swing cap, that reference is flown instead of a
    #: settle; 0: none.
    min_time_s: float = 0.0

    @property
    def longest_s(self) -> float:
        """The longest settle [s]."""
        return self.duration_s + EXTENSION_S

    def response(self, model: PaperModel) -> SettleResponse:
        """The longest settle's LQR and its response for the planning model (computed once
        per duration, load, step and cost: about 0.1 s)."""
        return _response(self.longest_s, model.load, model.tau, self.cost)

    def min_time_response(self, model: PaperModel) -> SettleResponse:
        """The LQR that tracks a minimum-time reference (the settle's cost, ``min_time_s``
        long; a reference of ``n`` steps is tracked by its last ``n`` gains)."""
        return _response(self.min_time_s, model.load, model.tau, self.cost)

    def swing_cap_deg(self, max_swing_deg: float = 0.0) -> float:
        """The swing a settle is held to [deg]: the budget ``max_swing_deg`` where there is
        one (> 0), else ``swing_deg``."""
        return max_swing_deg if max_swing_deg > 0.0 else self.swing_deg

    def within_region(self, state) -> bool:
        """Whether ``state`` is within ``radius_m`` of the goal and slower than
        ``speed_m_s``, where a settle may hand over."""
        x, y, z, vx, vy, vz = (float(s) for s in state[:6])
        return (x * x + y * y + z * z <= self.radius_m ** 2
                and vx * vx + vy * vy + vz * vz <= self.speed_m_s ** 2)

    def start_one(self, state, response: SettleResponse, max_swing_deg: float = 0.0
                  ) -> int | None:
        """The step of ``response`` a settle from ``state`` (10 floats) starts at (the
        shortest settle within the limits), or None where none hands over; ``max_swing_deg``
        > 0 is the swing budget [deg]."""
        if not self.within_region(state):
            return None
        swing = math.radians(self.swing_cap_deg(max_swing_deg))
        tau = self.longest_s / len(response.gains)
        return response.shortest_start(state, int(round(self.duration_s / tau)), swing)


@numba.njit(cache=True)
def _shortest_start(rows, offsets, x, latest, limit, swing):
    """:meth:`SettleResponse.shortest_start` compiled: from the latest start down, each
    settle's predicted actions and swing row by row, leaving a settle at its first row
    beyond a limit. The rows are walked from the settle's end: its terminal weight makes the
    last actions the largest, so a settle that fails mostly fails there (four times faster
    than from its start, on the states of three plans' near regions). Returns -1 where none
    is within them."""
    for k in range(latest, -1, -1):
        within = True
        for r in range(offsets[k + 1] - 1, offsets[k] - 1, -1):
            amplitude = 0.0
            for c in range(7):
                acc = 0.0
                for j in range(10):
                    acc += rows[r, c, j] * x[j]
                if c < 3:
                    if abs(acc) > limit:
                        within = False
                        break
                else:
                    amplitude += acc * acc
            if not within or math.sqrt(amplitude) > swing:
                within = False
                break
        if within:
            return k
    return -1


@functools.lru_cache(maxsize=4)
def _response(duration: float, load, tau: float, cost: DPCost) -> SettleResponse:
    return SettleResponse.of(duration, PaperModel(load, tau), cost)


def settle_action(gains: np.ndarray, k: int, state) -> np.ndarray:
    """The settle's acceleration [m/s^2] (3,) at its step ``k`` for the state (10,)."""
    return np.clip(-gains[k] @ np.asarray(state, float), -ACTION_LIMIT_M_S2, ACTION_LIMIT_M_S2)
