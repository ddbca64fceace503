"""Trajectories as CSV: one row per 50 Hz step, world frame, SI units, angles in radians."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..dynamics.state import P

__all__ = ['CSV_COLUMNS', 'write_trajectory_csv', 'read_trajectory_csv']

CSV_COLUMNS = ('t', 'x', 'y', 'z', 'vx', 'vy', 'vz', 'phi', 'theta', 'phi_dot', 'theta_dot',
               'ax', 'ay', 'az')


def write_trajectory_csv(path: str | Path, states: np.ndarray, actions: np.ndarray, tau: float,
                         goal: np.ndarray = np.zeros(3)) -> None:
    """Write states (T + 1, 10), relative to ``goal`` (3,) [m], and actions (T, 3).

    Positions are written in the world frame (state + goal). The action on row ``k`` is the
    acceleration applied from ``t_k`` to ``t_k + tau``; the last row has none (zeros).
    """
    states = np.asarray(states, float).copy()
    states[:, P] += goal
    acts = np.vstack([np.asarray(actions, float).reshape(-1, 3), np.zeros((1, 3))])
    with open(path, 'w', newline='') as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        for k, (s, a) in enumerate(zip(states, acts)):
            writer.writerow([f'{k * tau:.2f}'] + [f'{x:.9g}' for x in np.concatenate([s, a])])


def read_trajectory_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a trajectory CSV as arrays, keyed by :data:`CSV_COLUMNS`."""
    data = np.genfromtxt(path, delimiter=',', names=True)
    return {name: np.asarray(data[name]) for name in CSV_COLUMNS}
