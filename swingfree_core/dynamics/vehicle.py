"""A quadrotor that tracks setpoints, carrying the load on a rigid cable.

The vehicle's commanded acceleration is a PD law on the setpoint error with acceleration
feed-forward, ``a_cmd = a_sp + kp (p_sp - p) + kd (v_sp - v)``, limited to ``max_accel``; the
achieved acceleration follows it through a first-order lag of time constant ``lag``. The load
hangs on a rigid cable, simulated with :class:`~swingfree_core.model.PendulumModel`.
World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .models import PendulumModel
from .state import ETA, LoadParams, P, V, load_offset

__all__ = ['TrackingGains', 'TrackingVehicle']


@dataclass(frozen=True)
class TrackingGains:
    """Setpoint tracking of the simulated autopilot.

    kp [1/s^2], kd [1/s]: PD gains; lag [s]: first-order lag of the achieved acceleration;
    max_accel [m/s^2]: per-axis limit of the commanded acceleration.
    """

    kp: float = 12.0
    kd: float = 7.0
    lag: float = 0.03
    max_accel: float = 6.0


class TrackingVehicle:
    """State: position, velocity, achieved acceleration and the load's angles and rates."""

    def __init__(self, position=(0.0, 0.0, 0.0), swing=(0.0, 0.0),
                 load: LoadParams = LoadParams(), gains: TrackingGains = TrackingGains(),
                 max_substep: float = 0.002) -> None:
        self.load = load
        self.gains = gains
        self.max_substep = float(max_substep)
        self.state = np.zeros(10)
        self.state[P] = position
        self.state[ETA] = swing
        self.acceleration = np.zeros(3)
        self.setpoint: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        # External force on the load per unit load mass [m/s^2], world frame (wind); the
        # vehicle is taken to be much heavier, so only the swing feels it.
        self.load_force = np.zeros(3)

    def command(self, position, velocity, acceleration) -> None:
        """Track a new setpoint from now on (world frame)."""
        self.setpoint = (np.asarray(position, float), np.asarray(velocity, float),
                         np.asarray(acceleration, float))

    def _commanded(self) -> np.ndarray:
        if self.setpoint is None:  # hover where it is until told otherwise
            p_sp, v_sp, a_sp = self.state[P], np.zeros(3), np.zeros(3)
        else:
            p_sp, v_sp, a_sp = self.setpoint
        g = self.gains
        a = a_sp + g.kp * (p_sp - self.state[P]) + g.kd * (v_sp - self.state[V])
        return np.clip(a, -g.max_accel, g.max_accel)

    def advance(self, duration: float) -> None:
        """Integrate ``duration`` seconds in sub-steps of at most ``max_substep``."""
        if duration <= 0.0:
            return
        n = int(np.ceil(duration / self.max_substep))
        h = duration / n
        model = PendulumModel(self.load, tau=h, substeps=1)
        alpha = h / (self.gains.lag + h)
        wind = bool(np.any(self.load_force))
        for _ in range(n):
            self.acceleration += alpha * (self._commanded() - self.acceleration)
            if wind:
                # A force on the load is, to the pendulum, the pivot accelerating the other way.
                swung = model.step(self.state, self.acceleration - self.load_force)
                moved = model.step(self.state, self.acceleration)
                swung[P], swung[V] = moved[P], moved[V]
                self.state = swung
            else:
                self.state = model.step(self.state, self.acceleration)

    def push(self, velocity) -> None:
        """A knock on the load: ``velocity`` (3,) [m/s] world frame added to the load's,
        across the cable (the component along the taut cable is taken up by it)."""
        dv = np.asarray(velocity, float)
        phi, theta = self.state[6], self.state[7]
        length = self.load.cable_length
        # Partial derivatives of the load offset with respect to phi and theta.
        d_phi = length * np.array([-np.sin(phi) * np.sin(theta), np.cos(phi),
                                   np.sin(phi) * np.cos(theta)])
        d_theta = length * np.array([np.cos(phi) * np.cos(theta), 0.0,
                                     np.cos(phi) * np.sin(theta)])
        jac = np.stack([d_phi, d_theta], axis=1)
        rates, *_ = np.linalg.lstsq(jac, dv, rcond=None)
        self.state[8:10] += rates

    def knock(self, rate) -> None:
        """Add ``rate`` = (phi_dot, theta_dot) [rad/s] to the load's swing rates at once."""
        self.state[8:10] += np.asarray(rate, float)

    @property
    def vehicle_position(self) -> np.ndarray:
        return self.state[P].copy()

    @property
    def load_position(self) -> np.ndarray:
        return self.state[P] + load_offset(self.state[ETA], self.load.cable_length)
