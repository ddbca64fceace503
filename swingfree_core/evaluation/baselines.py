"""Baselines of the same duration as a learned trajectory: cubic, dynamic programming, and
input shaping (ZV, ZVD).

Each baseline is a :class:`Controller`: ``action(k, state)`` gives the acceleration [m/s^2]
for step ``k`` (0-based) from the state relative to the goal, so every method runs on the
same simulators through :func:`execute`. Cubic and shaped trajectories are open loop
(feed-forward accelerations); the DP baseline is the optimal time-varying feedback of its
finite-horizon problem. World frame ENU; states relative to the goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..defaults import ACTION_LIMIT_M_S2, TAU_S
from ..dynamics.models import PaperModel
from ..dynamics.protocol import Dynamics
from ..dynamics.state import ETA, ETA_DOT, LoadParams, P, V
from ..errors import ConfigError
from ..planning.settle import DPCost, linearize, lqr_gains, settle_action

__all__ = ['Controller', 'OpenLoop', 'cubic', 'minimum_jerk', 'shaped', 'DPCost', 'dp_lqr',
           'execute', 'zv_shaper', 'zvd_shaper', 'linearize', 'LinearModel']

ACCEL_LIMIT = ACTION_LIMIT_M_S2


class Controller:
    """Produces one acceleration per step."""

    @property
    def steps(self) -> int:  # pragma: no cover
        raise NotImplementedError

    def action(self, k: int, state: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


@dataclass
class OpenLoop(Controller):
    """A fixed acceleration sequence (steps, 3), replayed whatever the state."""

    accelerations: np.ndarray
    name: str = 'open loop'

    @property
    def steps(self) -> int:
        return len(self.accelerations)

    def action(self, k: int, state: np.ndarray) -> np.ndarray:
        return self.accelerations[k]


def _step_averages(acc_fn, duration: float, tau: float) -> np.ndarray:
    """Mean of a continuous acceleration profile over each step (Simpson's rule), (n, 3)."""
    n = int(round(duration / tau))
    t0 = np.arange(n) * tau
    return (acc_fn(t0) + 4.0 * acc_fn(t0 + tau / 2) + acc_fn(t0 + tau)) / 6.0


def cubic(start: np.ndarray, duration: float, tau: float = TAU_S) -> OpenLoop:
    """Cubic from ``start`` (10,) to rest at the goal in ``duration`` [s].

    Hermite form ``p(s) = p0 (2s^3 - 3s^2 + 1) + T v0 (s^3 - 2s^2 + s)``, ``s = t / T``: the
    rest-to-rest cubic ``p0 (1 - 3s^2 + 2s^3)`` when the start velocity is zero.
    """
    p0 = np.asarray(start, float)[P]
    v0 = np.asarray(start, float)[V]

    def acc(t):
        s = np.clip(t / duration, 0.0, 1.0)[:, None]
        return (p0 * (12.0 * s - 6.0) + duration * v0 * (6.0 * s - 4.0)) / duration**2

    return OpenLoop(_step_averages(acc, duration, tau), 'cubic')


def minimum_jerk(start: np.ndarray, duration: float, tau: float = TAU_S) -> OpenLoop:
    """Rest-to-rest quintic (minimum jerk) from ``start`` to the goal in ``duration`` [s]."""
    return OpenLoop(_step_averages(_min_jerk_acc(np.asarray(start, float)[P], duration),
                                   duration, tau), 'minimum jerk')


def _min_jerk_acc(p0: np.ndarray, duration: float):
    def acc(t):
        s = np.clip(t / duration, 0.0, 1.0)[:, None]
        inside = ((t >= 0) & (t <= duration))[:, None]
        return np.where(inside, -p0 * (60 * s - 180 * s**2 + 120 * s**3) / duration**2, 0.0)
    return acc


def zv_shaper(load: LoadParams = LoadParams()) -> tuple[np.ndarray, np.ndarray]:
    """Zero-vibration shaper for the undamped pendulum: amplitudes (2,) and times (2,) [s]."""
    half_period = math.pi / math.sqrt(load.gravity / load.cable_length)
    return np.array([0.5, 0.5]), np.array([0.0, half_period])


def zvd_shaper(load: LoadParams = LoadParams()) -> tuple[np.ndarray, np.ndarray]:
    """Zero-vibration-derivative shaper: amplitudes (3,) and times (3,) [s]."""
    half_period = math.pi / math.sqrt(load.gravity / load.cable_length)
    return np.array([0.25, 0.5, 0.25]), np.array([0.0, half_period, 2 * half_period])


def shaped(start: np.ndarray, duration: float, shaper: tuple[np.ndarray, np.ndarray],
           tau: float = TAU_S, name: str = 'shaped') -> OpenLoop:
    """A minimum-jerk trajectory convolved with ``shaper``, lasting ``duration`` in total.

    The unshaped reference lasts ``duration - shaper length``. Raises :class:`ConfigError` if
    that is not positive or if the shaped acceleration would exceed the action limit.
    """
    amplitudes, times = shaper
    base = duration - times[-1]
    if base <= 0:
        raise ConfigError(f'{name}: duration {duration:.2f} s is shorter than the shaper '
                          f'({times[-1]:.2f} s)')
    ref = _min_jerk_acc(np.asarray(start, float)[P], base)

    def acc(t):
        return sum(a * ref(t - ti) for a, ti in zip(amplitudes, times))

    accelerations = _step_averages(acc, duration, tau)
    if np.max(np.abs(accelerations)) > ACCEL_LIMIT + 1e-9:
        raise ConfigError(f'{name}: peak acceleration {np.max(np.abs(accelerations)):.2f} '
                          f'm/s^2 exceeds {ACCEL_LIMIT} m/s^2')
    return OpenLoop(accelerations, name)


class LinearModel:
    """A linear model ``x' = A x + B a``: by default the paper model linearized about hover
    at the goal (what the DP baseline plans with)."""

    is_affine = False
    name = 'linear'

    def __init__(self, model: PaperModel | None = None) -> None:
        model = model or PaperModel()
        self.A, self.B = linearize(model)
        self.load, self.tau = model.load, model.tau

    @classmethod
    def pendulum(cls, load: LoadParams = LoadParams(), tau: float = TAU_S) -> 'LinearModel':
        """The continuous linear pendulum on an accelerating pivot, ``phi'' = (-a_y - g phi)/L``,
        ``theta'' = (-a_x - g theta)/L``, discretized exactly for a zero-order-hold action
        (unlike the paper's integrator, it neither adds nor loses energy)."""
        from scipy.linalg import expm
        w2 = load.gravity / load.cable_length
        Ac, Bc = np.zeros((10, 10)), np.zeros((10, 3))
        Ac[P, V] = np.eye(3)
        Ac[ETA, ETA_DOT] = np.eye(2)
        Ac[8, 6] = Ac[9, 7] = -w2
        Bc[V, :] = np.eye(3)
        Bc[8, 1] = Bc[9, 0] = -1.0 / load.cable_length
        M = np.zeros((13, 13))
        M[:10, :10], M[:10, 10:] = Ac, Bc
        E = expm(M * tau)
        obj = cls.__new__(cls)
        obj.A, obj.B, obj.load, obj.tau = E[:10, :10], E[:10, 10:], load, tau
        return obj

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        return np.asarray(states, float) @ self.A.T + np.asarray(actions, float) @ self.B.T


@dataclass
class _LQRPolicy(Controller):
    gains: np.ndarray  # (steps, 3, 10)
    name: str = 'DP'

    @property
    def steps(self) -> int:
        return len(self.gains)

    def action(self, k: int, state: np.ndarray) -> np.ndarray:
        return settle_action(self.gains, k, state)


def dp_lqr(duration: float, model: PaperModel | None = None, cost: DPCost = DPCost()
           ) -> Controller:
    """Finite-horizon DP on the linearized paper model: the backward Riccati recursion, which
    is the exact DP for linear dynamics and quadratic cost. Returns the time-varying
    feedback ``a_k = -K_k x_k`` (clipped to the action limits)."""
    return _LQRPolicy(lqr_gains(duration, model, cost))


def execute(controller: Controller, simulator: Dynamics, start: np.ndarray) -> tuple[np.ndarray,
                                                                            np.ndarray]:
    """Run ``controller`` for its steps from ``start`` (10,); states (n+1, 10), actions (n, 3)."""
    states = [np.asarray(start, float)]
    actions = []
    for k in range(controller.steps):
        a = np.asarray(controller.action(k, states[-1]), float)
        actions.append(a)
        states.append(simulator.step(states[-1], a))
    return np.array(states), np.array(actions).reshape(-1, 3)
