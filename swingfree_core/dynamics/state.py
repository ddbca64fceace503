"""The 10-D state, the load and the geometry of the cable.

State layout (10 components, last axis), relative to the goal, ENU world frame (z up):

====== ========= ===========================================
index  name      meaning
====== ========= ===========================================
0:3    p         vehicle position [m]
3:6    v         vehicle velocity [m/s]
6:8    eta       load angles (phi, theta) [rad]
8:10   eta_dot   load angle rates [rad/s]
====== ========= ===========================================

``phi`` displaces the load towards +y and ``theta`` towards +x: the load sits at
``L * (cos(phi) sin(theta), sin(phi), -cos(phi) cos(theta))`` relative to the vehicle.
Swing is ``|eta|``, the Euclidean norm of the two angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..defaults import CABLE_LENGTH_M, GRAVITY_M_S2
from ..errors import ConfigError

__all__ = ['P', 'V', 'ETA', 'ETA_DOT', 'SWING', 'STATE_DIM', 'LoadParams', 'make_state',
           'load_offset', 'swing_angles_from_positions', 'swing_deg', 'angles_swing_deg']

P = slice(0, 3)
V = slice(3, 6)
ETA = slice(6, 8)
ETA_DOT = slice(8, 10)
SWING = slice(6, 10)  # eta and eta_dot together: the load's own state
STATE_DIM = 10


@dataclass(frozen=True)
class LoadParams:
    """Cable and environment.

    Attributes
    ----------
    cable_length : float
        Distance from the vehicle's attachment point to the load's centre [m].
    gravity : float
        Gravitational acceleration [m/s^2].
    """

    cable_length: float = CABLE_LENGTH_M
    gravity: float = GRAVITY_M_S2

    def __post_init__(self) -> None:
        for name in ('cable_length', 'gravity'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f'{name} must be a positive number, got {value!r}')


def make_state(position=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), swing=(0.0, 0.0),
               swing_rate=(0.0, 0.0)) -> np.ndarray:
    """Build one state vector, shape (10,), from its parts (SI units, radians)."""
    return np.concatenate([np.asarray(position, float), np.asarray(velocity, float),
                           np.asarray(swing, float), np.asarray(swing_rate, float)])


def load_offset(eta: np.ndarray, cable_length: float) -> np.ndarray:
    """Load position relative to the vehicle [m], shape (..., 3), for angles (..., 2) [rad]."""
    eta = np.asarray(eta, float)
    phi, theta = eta[..., 0], eta[..., 1]
    return cable_length * np.stack(
        [np.cos(phi) * np.sin(theta), np.sin(phi), -np.cos(phi) * np.cos(theta)], axis=-1)


def swing_angles_from_positions(vehicle: np.ndarray, load: np.ndarray) -> np.ndarray:
    """Load angles (phi, theta) [rad], shape (..., 2), from world positions (..., 3) [m].

    Inverse of :func:`load_offset`; the cable length is taken from the distance itself, so
    mocap markers that are not exactly ``L`` apart still give the right angles.
    """
    d = np.asarray(load, float) - np.asarray(vehicle, float)
    length = np.linalg.norm(d, axis=-1)
    phi = np.arcsin(np.clip(d[..., 1] / np.where(length > 0, length, 1.0), -1.0, 1.0))
    theta = np.arctan2(d[..., 0], -d[..., 2])
    return np.stack([phi, theta], axis=-1)


def angles_swing_deg(eta: np.ndarray) -> np.ndarray:
    """Swing magnitude ``|eta|`` [deg], shape (...,), of load angles (..., 2) [rad]."""
    return np.degrees(np.linalg.norm(np.asarray(eta, float), axis=-1))


def swing_deg(states: np.ndarray) -> np.ndarray:
    """Swing magnitude ``|eta|`` [deg], shape (...,), of states (..., 10)."""
    return angles_swing_deg(np.asarray(states, float)[..., ETA])
