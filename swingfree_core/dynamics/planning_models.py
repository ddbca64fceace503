"""Planning models by name, and one with the pendulum's physics and the paper model's step.

:class:`~.models.PaperModel` takes the vertical acceleration with the opposite sign to the
real pendulum (``a_z - g`` where the pendulum has ``-(a_z + g)``): it predicts a *stiffer*
pendulum while the vehicle accelerates down, and a budget planned on it is broken on the
pendulum model when a plan climbs or descends hard (docs/method.md, "What it does not
promise"). :class:`PendulumStepModel` takes the angular accelerations of
:class:`~.models.PendulumModel` (its centripetal and Coriolis terms, and ``a_z + g``) at the
step's start state and integrates them over the step as the paper model does, so the next
state stays affine in the action: the exact argmax, the swing budget and the governor work on
it unchanged. It is a planning model only; the pendulum model (RK4) is the simulator.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..defaults import TAU_S
from ..errors import ConfigError
from .models import PaperModel, PendulumModel, held_step, held_swing_step
from .state import LoadParams

__all__ = ['PendulumStepModel', 'PLANNING_MODEL_NAMES', 'make_planning_model']

#: ``planning_model`` values: the paper's equations, or the pendulum's.
PLANNING_MODEL_NAMES = ('paper', 'pendulum')


@numba.njit(cache=True)
def _affine(state, tau, length, g):
    """:meth:`PendulumStepModel.affine_one`: ``c`` (10,), ``B`` (10, 3)."""
    phi, theta, phi_d, theta_d = state[6], state[7], state[8], state[9]
    sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    m_phi = (sp * st / length, -cp / length, -sp * ct / length)
    m_theta = (-ct / (length * cp), 0.0, -st / (length * cp))
    acc_phi = -sp * cp * theta_d * theta_d + g * m_phi[2]
    acc_theta = 2.0 * (sp / cp) * phi_d * theta_d + g * m_theta[2]
    return held_swing_step(state, tau, m_phi, m_theta, acc_phi, acc_theta)


class PendulumStepModel:
    """The pendulum's angular accelerations at the step's start, held over the step.

    Agrees with :class:`~.models.PaperModel` to first order about hover (the same linear
    pendulum, so the same governor and settle), and with the pendulum model's RK4 step to
    ``O(tau^2)`` in the angles. Affine in the action (``is_affine``).
    """

    is_affine = True
    name = 'pendulum_step'

    def __init__(self, load: LoadParams = LoadParams(), tau: float = TAU_S) -> None:
        self.load = load
        self.tau = tau
        self._pendulum = PendulumModel(load, tau)

    def swing_acceleration(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Load angle accelerations [rad/s^2], shape (..., 2), of full states (..., 10)."""
        return self._pendulum.swing_acceleration(states, actions)

    def affine_one(self, state) -> tuple[np.ndarray, np.ndarray]:
        """``c`` (10,) and ``B`` (10, 3) with ``step(state, a) == c + B a`` (compiled, for
        one state; tested against :meth:`step`)."""
        return _affine(np.asarray(state, float), self.tau, self.load.cable_length,
                       self.load.gravity)

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Next states, same contract as :meth:`PaperModel.step`."""
        return held_step(states, actions, self.tau, self.swing_acceleration)


def make_planning_model(name: str, load: LoadParams = LoadParams(), tau: float = TAU_S):
    """The model a planner predicts with: ``paper`` (:class:`PaperModel`, the paper's
    equations) or ``pendulum`` (:class:`PendulumStepModel`)."""
    if name == 'paper':
        return PaperModel(load, tau)
    if name == 'pendulum':
        return PendulumStepModel(load, tau)
    raise ConfigError(f"unknown planning model '{name}': choose "
                      f"{', '.join(PLANNING_MODEL_NAMES)}")
