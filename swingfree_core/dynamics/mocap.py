"""What a mocap system makes of true positions: noisy, late, sometimes missing.

Stamps are the capture time [s]; positions world frame [m].
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ['MocapChannel']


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
