"""A quadrotor that tracks setpoints, carrying the load, and the mocap that watches it.

The vehicle's commanded acceleration is a PD law on the setpoint error with acceleration
feed-forward, ``a_cmd = a_sp + kp (p_sp - p) + kd (v_sp - v)``, limited to ``max_accel``; the
achieved acceleration follows it through a first-order lag of time constant ``lag``. The load
hangs on a rigid cable, simulated with :class:`~swingfree_core.model.PendulumModel`.
World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .model import LoadParams, PendulumModel, load_offset

__all__ = ['TrackingGains', 'TrackingVehicle', 'MocapChannel']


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
        self.state[:3] = position
        self.state[6:8] = swing
        self.acceleration = np.zeros(3)
        self.setpoint: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def command(self, position, velocity, acceleration) -> None:
        """Track a new setpoint from now on (world frame)."""
        self.setpoint = (np.asarray(position, float), np.asarray(velocity, float),
                         np.asarray(acceleration, float))

    def _commanded(self) -> np.ndarray:
        if self.setpoint is None:  # hover where it is until told otherwise
            p_sp, v_sp, a_sp = self.state[:3], np.zeros(3), np.zeros(3)
        else:
            p_sp, v_sp, a_sp = self.setpoint
        g = self.gains
        a = a_sp + g.kp * (p_sp - self.state[:3]) + g.kd * (v_sp - self.state[3:6])
        return np.clip(a, -g.max_accel, g.max_accel)

    def advance(self, duration: float) -> None:
        """Integrate ``duration`` seconds in sub-steps of at most ``max_substep``."""
        if duration <= 0.0:
            return
        n = int(np.ceil(duration / self.max_substep))
        h = duration / n
        model = PendulumModel(self.load, tau=h, substeps=1)
        alpha = h / (self.gains.lag + h)
        for _ in range(n):
            self.acceleration += alpha * (self._commanded() - self.acceleration)
            self.state = model.step(self.state, self.acceleration)

    @property
    def vehicle_position(self) -> np.ndarray:
        return self.state[:3].copy()

    @property
    def load_position(self) -> np.ndarray:
        return self.state[:3] + load_offset(self.state[6:8], self.load.cable_length)


class MocapChannel:
    """Turns true positions into what a mocap system delivers: noisy, late, sometimes missing.

    Parameters
    ----------
    noise_std : Gaussian position noise per axis [m]
    latency : delay between capture and delivery [s]; the stamp stays the capture time
    dropout : probability that a capture is never delivered
    seed : random seed
    """

    def __init__(self, noise_std: float = 0.0, latency: float = 0.0, dropout: float = 0.0,
                 seed: int = 0) -> None:
        self.noise_std = float(noise_std)
        self.latency = float(latency)
        self.dropout = float(dropout)
        self.rng = np.random.default_rng(seed)
        self._queue: deque[tuple[float, np.ndarray, np.ndarray]] = deque()

    def capture(self, stamp: float, vehicle: np.ndarray, load: np.ndarray) -> None:
        if self.dropout > 0.0 and self.rng.random() < self.dropout:
            return
        if self.noise_std > 0.0:
            vehicle = vehicle + self.rng.normal(0.0, self.noise_std, 3)
            load = load + self.rng.normal(0.0, self.noise_std, 3)
        self._queue.append((stamp, vehicle, load))

    def deliver(self, now: float) -> list[tuple[float, np.ndarray, np.ndarray]]:
        """Captures whose latency has passed at ``now``: (stamp, vehicle, load) each."""
        out = []
        while self._queue and self._queue[0][0] + self.latency <= now + 1e-9:
            out.append(self._queue.popleft())
        return out
