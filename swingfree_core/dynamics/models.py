"""Simulators of a rotorcraft carrying a cable-suspended load, each a
:class:`~swingfree_core.dynamics.protocol.Dynamics`.

The action is the vehicle's linear acceleration [m/s^2] in the world frame, held constant over
one step of ``tau`` seconds. Every model has ``step(states, actions)``, vectorized over any
leading axes that broadcast. State layout: :mod:`swingfree_core.dynamics.state`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..defaults import TAU_S
from ..errors import ConfigError
from .protocol import Dynamics
from .state import ETA, ETA_DOT, STATE_DIM, SWING, LoadParams, P, V

__all__ = ['PaperModel', 'PendulumModel', 'NoisyModel', 'make_model', 'affine_next',
           'SIMULATOR_NAMES']

SIMULATOR_NAMES = ('paper', 'noisy', 'pendulum')


def _integrate_vehicle(states: np.ndarray, actions: np.ndarray, tau: float):
    """Exact position and velocity update for an acceleration held over ``tau`` (eq. 2)."""
    p, v = states[..., P], states[..., V]
    return p + tau * v + 0.5 * tau * tau * actions, v + tau * actions


def held_step(states, actions, tau: float, swing_acceleration) -> np.ndarray:
    """Next states (broadcast shape, last axis 10) of a step of ``tau`` [s] over which the
    action and the angular accelerations ``swing_acceleration(states, actions)`` (..., 2)
    [rad/s^2], taken at the step's start, are held."""
    states = np.asarray(states, float)
    actions = np.asarray(actions, float)
    p, v = _integrate_vehicle(states, actions, tau)
    shape = p.shape[:-1]
    states = np.broadcast_to(states, shape + (STATE_DIM,))
    acc = swing_acceleration(states, np.broadcast_to(actions, shape + (3,)))
    eta, eta_dot = states[..., ETA], states[..., ETA_DOT]
    out = np.empty(shape + (STATE_DIM,))
    out[..., P], out[..., V] = p, v
    out[..., ETA] = eta + tau * eta_dot + 0.5 * tau * tau * acc
    out[..., ETA_DOT] = eta_dot + tau * acc
    return out


@numba.njit(cache=True)
def _affine(state, tau, length, g):
    """:meth:`PaperModel.affine_one` (the same arithmetic as :meth:`PaperModel.step`)."""
    phi, theta = state[6], state[7]
    sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    m_phi = (st * sp / length, -cp / length, ct * sp / length)
    m_theta = (-ct * cp / length, 0.0, cp * st / length)
    return held_swing_step(state, tau, m_phi, m_theta, -g * m_phi[2], -g * m_theta[2])


@numba.njit(cache=True)
def held_swing_step(state, tau, m_phi, m_theta, acc_phi, acc_theta):
    """``c`` (10,), ``B`` (10, 3) of one step whose angular accelerations, held over it, are
    ``acc + m . a`` [rad/s^2] (``m_phi``, ``m_theta``: 3-tuples); the vehicle a double
    integrator."""
    phi, theta, phi_d, theta_d = state[6], state[7], state[8], state[9]
    h = 0.5 * tau * tau
    c = np.empty(10)
    B = np.zeros((10, 3))
    for i in range(3):
        c[i] = state[i] + tau * state[3 + i]
        c[3 + i] = state[3 + i]
        B[i, i] = h
        B[3 + i, i] = tau
    c[6] = phi + tau * phi_d + h * acc_phi
    c[7] = theta + tau * theta_d + h * acc_theta
    c[8] = phi_d + tau * acc_phi
    c[9] = theta_d + tau * acc_theta
    for i in range(3):
        B[6, i] = h * m_phi[i]
        B[7, i] = h * m_theta[i]
        B[8, i] = tau * m_phi[i]
        B[9, i] = tau * m_theta[i]
    return c, B


@numba.njit(cache=True)
def affine_next(c, B, a):
    """``c + B a`` (10,) for one state's :meth:`PaperModel.affine_one` and an action (3,),
    summed left to right as plain floats would."""
    out = np.empty(10)
    for j in range(10):
        out[j] = c[j] + B[j, 0] * a[0] + B[j, 1] * a[1] + B[j, 2] * a[2]
    return out


class PaperModel:
    """The paper's simplified model, its eqs. (2)-(3), integrated as written.

    The swing dynamics use the matrix reconstructed from the paper::

        eta_ddot = (1/L) [[ sin(th)sin(ph), -cos(ph), cos(th)sin(ph)],
                          [-cos(th)cos(ph),  0,       cos(ph)sin(th)]] @ (a - (0, 0, g))

    which at small angles is the linear pendulum ``phi'' = (-a_y - g phi)/L`` and
    ``theta'' = (-a_x - g theta)/L``. The next state is affine in the action, which the
    exact planner relies on (``is_affine``).
    """

    is_affine = True
    name = 'paper'

    def __init__(self, load: LoadParams = LoadParams(), tau: float = TAU_S) -> None:
        self.load = load
        self.tau = tau

    def swing_acceleration(self, eta: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Load angle accelerations [rad/s^2], shape (..., 2)."""
        phi, theta = eta[..., 0], eta[..., 1]
        sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        ax, ay, az = actions[..., 0], actions[..., 1], actions[..., 2] - self.load.gravity
        phi_dd = st * sp * ax - cp * ay + ct * sp * az
        theta_dd = -ct * cp * ax + cp * st * az
        return np.stack([phi_dd, theta_dd], axis=-1) / self.load.cable_length

    def affine_one(self, state) -> tuple[np.ndarray, np.ndarray]:
        """``c`` (10,) and ``B`` (10, 3) with ``step(state, a) == c + B a``.

        For one state, compiled: the single-trajectory planner calls this every 20 ms step,
        where numpy's per-call overhead would dominate. Tested against :meth:`step`.
        """
        return _affine(np.asarray(state, float), self.tau, self.load.cable_length,
                       self.load.gravity)

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Next states, shape broadcast(states[..., :], actions[..., :]) with last axis 10."""
        return held_step(states, actions, self.tau,
                         lambda s, a: self.swing_acceleration(s[..., ETA], a))


class PendulumModel:
    """Rigid-cable spherical pendulum on an accelerating pivot, from its Lagrangian.

    Per unit load mass, with ``r(eta)`` the load offset of :func:`load_offset`, the Lagrangian
    in the pivot's frame is ``L^2/2 (phi'^2 + cos(phi)^2 theta'^2) + r . (g_vec - a)``, which
    gives the velocity-coupling (centripetal and Coriolis) terms::

        phi''   = -sin(phi)cos(phi) theta'^2
                  + (sin(phi)sin(theta) a_x - cos(phi) a_y - sin(phi)cos(theta)(a_z + g)) / L
        theta'' = 2 tan(phi) phi' theta'
                  - (cos(theta) a_x + sin(theta)(a_z + g)) / (L cos(phi))

    The vehicle's own motion is the exact double integrator; the angles are integrated with
    classical RK4 over ``substeps`` sub-intervals of each step (zero-order hold on ``a``).
    """

    is_affine = False
    name = 'pendulum'

    def __init__(self, load: LoadParams = LoadParams(), tau: float = TAU_S,
                 substeps: int = 4) -> None:
        self.load = load
        self.tau = tau
        self.substeps = int(substeps)

    def _angle_derivative(self, y: np.ndarray, actions: np.ndarray) -> np.ndarray:
        phi, theta, phi_d, theta_d = y[..., 0], y[..., 1], y[..., 2], y[..., 3]
        sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        g, length = self.load.gravity, self.load.cable_length
        ax, ay, az = actions[..., 0], actions[..., 1], actions[..., 2] + g
        phi_dd = -sp * cp * theta_d**2 + (sp * st * ax - cp * ay - sp * ct * az) / length
        theta_dd = 2.0 * (sp / cp) * phi_d * theta_d - (ct * ax + st * az) / (length * cp)
        return np.stack([phi_d, theta_d, phi_dd, theta_dd], axis=-1)

    def swing_acceleration(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Load angle accelerations [rad/s^2], shape (..., 2), of full states (..., 10)."""
        states = np.asarray(states, float)
        return self._angle_derivative(states[..., SWING], np.asarray(actions, float))[..., 2:]

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Next states, same contract as :meth:`PaperModel.step`."""
        states = np.asarray(states, float)
        actions = np.asarray(actions, float)
        p, v = _integrate_vehicle(states, actions, self.tau)
        y = np.broadcast_to(states[..., SWING], p.shape[:-1] + (4,)).copy()
        a = np.broadcast_to(actions, p.shape)
        h = self.tau / self.substeps
        for _ in range(self.substeps):
            k1 = self._angle_derivative(y, a)
            k2 = self._angle_derivative(y + 0.5 * h * k1, a)
            k3 = self._angle_derivative(y + 0.5 * h * k2, a)
            k4 = self._angle_derivative(y + h * k3, a)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return np.concatenate([p, v, y], axis=-1)

    def energy(self, states: np.ndarray) -> np.ndarray:
        """Load's mechanical energy per unit mass [J/kg] relative to a still pivot."""
        states = np.asarray(states, float)
        length, g = self.load.cable_length, self.load.gravity
        phi, theta = states[..., 6], states[..., 7]
        phi_d, theta_d = states[..., 8], states[..., 9]
        kinetic = 0.5 * length**2 * (phi_d**2 + np.cos(phi) ** 2 * theta_d**2)
        potential = -g * length * np.cos(phi) * np.cos(theta)
        return kinetic + potential


class NoisyModel:
    """Wraps a model; each predicted state component gets up to ``fraction`` relative noise.

    ``s' = s'_model * (1 + u)``, with ``u`` uniform in ``[-fraction, fraction]``, drawn
    independently per component from a seeded generator (the paper's "up to 5% uniform noise
    on the predicted state").
    """

    is_affine = False

    def __init__(self, model: Dynamics, fraction: float = 0.05, seed: int | None = 0) -> None:
        self.model = model
        self.fraction = float(fraction)
        self.rng = np.random.default_rng(seed)
        self.load = model.load
        self.tau = model.tau
        self.name = f'noisy-{model.name}'

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        clean = self.model.step(states, actions)
        return clean * (1.0 + self.rng.uniform(-self.fraction, self.fraction, clean.shape))


def make_model(name: str, load: LoadParams = LoadParams(), seed: int | None = 0,
               noise: float = 0.05) -> Dynamics:
    """Build a simulator by name: ``paper``, ``noisy`` (noisy paper model) or ``pendulum``."""
    if name == 'paper':
        return PaperModel(load)
    if name == 'noisy':
        return NoisyModel(PaperModel(load), noise, seed)
    if name == 'pendulum':
        return PendulumModel(load)
    raise ConfigError(f"unknown simulator '{name}': choose {', '.join(SIMULATOR_NAMES)}")
