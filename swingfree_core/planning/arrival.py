"""The arrival rule: when a trajectory has reached the goal, the same for every method and
simulator. States are relative to the goal (layout: :mod:`swingfree_core.dynamics.state`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..defaults import (
    ARRIVAL_RADIUS_M,
    ARRIVAL_SPEED_M_S,
    ARRIVAL_SWING_DEG,
    CABLE_LENGTH_M,
    GRAVITY_M_S2,
)
from ..dynamics.state import ETA, ETA_DOT, LoadParams, P, V

__all__ = ['ArrivalRule', 'swing_amplitude_sq', 'swing_amplitude_sq_one']


def swing_amplitude_sq(states: np.ndarray, omega2: float) -> np.ndarray:
    """Squared free-pendulum swing amplitude [rad^2], ``|eta|^2 + |eta_dot|^2 / omega^2``,
    shape (...,), of states (..., 10); ``omega2 = g / L`` [1/s^2]."""
    s = np.asarray(states, float)
    return np.sum(s[..., ETA] ** 2, axis=-1) + np.sum(s[..., ETA_DOT] ** 2, axis=-1) / omega2


def swing_amplitude_sq_one(swing, omega2: float) -> float:
    """:func:`swing_amplitude_sq` of one swing ``(phi, theta, phi_dot, theta_dot)`` [rad,
    rad/s] given as four floats (a state's ``[6:10]``)."""
    phi, theta, phi_dot, theta_dot = swing
    return phi * phi + theta * theta + (phi_dot * phi_dot + theta_dot * theta_dot) / omega2


@dataclass(frozen=True)
class ArrivalRule:
    """When a trajectory has reached the goal, an equilibrium.

    All three must hold: the vehicle is within ``radius`` [m] of the goal, slower than
    ``speed`` [m/s], and the load's swing amplitude is at most ``swing_deg`` [deg]. The
    amplitude is the angle a free linear pendulum with the current angles and rates would
    reach, ``sqrt(|eta|^2 + |eta_dot|^2 / omega^2)`` with ``omega = sqrt(g / L)``, so a load
    that is passing through the vertical fast does not count as at rest.
    """

    radius: float = ARRIVAL_RADIUS_M
    speed: float = ARRIVAL_SPEED_M_S
    swing_deg: float = ARRIVAL_SWING_DEG
    cable_length: float = CABLE_LENGTH_M
    gravity: float = GRAVITY_M_S2

    @classmethod
    def for_load(cls, load: LoadParams, radius: float = ARRIVAL_RADIUS_M) -> 'ArrivalRule':
        """The rule for a load's cable and gravity."""
        return cls(radius=radius, cable_length=load.cable_length, gravity=load.gravity)

    def swing_amplitude(self, states: np.ndarray) -> np.ndarray:
        """Free-pendulum swing amplitude [rad], shape (...,)."""
        return np.sqrt(swing_amplitude_sq(states, self.gravity / self.cable_length))

    def arrived_one(self, state) -> bool:
        """:meth:`arrived` for one state given as 10 floats."""
        x, y, z, vx, vy, vz, phi, theta, phi_d, theta_d = state
        amp2 = phi * phi + theta * theta + (phi_d * phi_d + theta_d * theta_d) \
            * self.cable_length / self.gravity
        return (x * x + y * y + z * z <= self.radius ** 2
                and vx * vx + vy * vy + vz * vz <= self.speed ** 2
                and amp2 <= math.radians(self.swing_deg) ** 2)

    def arrived(self, states: np.ndarray) -> np.ndarray:
        s = np.asarray(states, float)
        return ((np.linalg.norm(s[..., P], axis=-1) <= self.radius)
                & (np.linalg.norm(s[..., V], axis=-1) <= self.speed)
                & (self.swing_amplitude(s) <= np.radians(self.swing_deg)))
