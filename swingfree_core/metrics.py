"""Arrival rule and trajectory metrics, the same for every method and simulator.

States are relative to the goal (see :mod:`swingfree_core.model`); swing is ``|eta|``, the
Euclidean norm of the two load angles, reported in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import ETA, ETA_DOT, P, V

__all__ = ['ArrivalRule', 'TrajectoryMetrics', 'trajectory_metrics', 'swing_deg']


@dataclass(frozen=True)
class ArrivalRule:
    """When a trajectory has reached the goal, an equilibrium.

    All three must hold: the vehicle is within ``radius`` [m] of the goal, slower than
    ``speed`` [m/s], and the load's swing amplitude is at most ``swing_deg`` [deg]. The
    amplitude is the angle a free linear pendulum with the current angles and rates would
    reach, ``sqrt(|eta|^2 + |eta_dot|^2 / omega^2)`` with ``omega = sqrt(g / L)``, so a load
    that is passing through the vertical fast does not count as at rest.
    """

    radius: float = 0.05
    speed: float = 0.05
    swing_deg: float = 1.0
    cable_length: float = 0.62
    gravity: float = 9.81

    @classmethod
    def for_load(cls, load, radius: float = 0.05) -> 'ArrivalRule':
        """The rule for a load's cable and gravity (:class:`~swingfree_core.model.LoadParams`)."""
        return cls(radius=radius, cable_length=load.cable_length, gravity=load.gravity)

    def swing_amplitude(self, states: np.ndarray) -> np.ndarray:
        """Free-pendulum swing amplitude [rad], shape (...,)."""
        s = np.asarray(states, float)
        omega2 = self.gravity / self.cable_length
        return np.sqrt(np.sum(s[..., ETA] ** 2, axis=-1)
                       + np.sum(s[..., ETA_DOT] ** 2, axis=-1) / omega2)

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


def swing_deg(states: np.ndarray) -> np.ndarray:
    """Swing magnitude ``|eta|`` [deg], shape (...,)."""
    return np.degrees(np.linalg.norm(np.asarray(states, float)[..., ETA], axis=-1))


@dataclass
class TrajectoryMetrics:
    """Summary of one trajectory (SI units, swing in degrees)."""

    reached: bool
    arrival_time_s: float
    final_distance_m: float
    final_swing_deg: float
    max_swing_deg: float
    steps: int

    def as_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                for k, v in self.__dict__.items()}


def trajectory_metrics(states: np.ndarray, reached: bool, tau: float) -> TrajectoryMetrics:
    """Metrics of one trajectory's states (steps + 1, 10)."""
    steps = len(states) - 1
    final = states[-1]
    return TrajectoryMetrics(
        reached=bool(reached),
        arrival_time_s=float(steps * tau) if reached else float('nan'),
        final_distance_m=float(np.linalg.norm(final[P])),
        final_swing_deg=float(swing_deg(final)),
        max_swing_deg=float(np.max(swing_deg(states))),
        steps=int(steps))
