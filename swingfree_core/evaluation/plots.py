"""Figures (PNG, matplotlib's Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..defaults import CABLE_LENGTH_M
from ..dynamics.state import ETA, P, V, load_offset, swing_deg

__all__ = ['plot_trajectory', 'plot_convergence']


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path: str | Path, dpi: int = 110, rect=None) -> None:
    import matplotlib.pyplot as plt
    fig.tight_layout(rect=rect)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def plot_trajectory(path: str | Path, states: np.ndarray, actions: np.ndarray, tau: float,
                    title: str = '') -> None:
    """Position, velocity, load angles and acceleration over time, one panel each."""
    plt = _pyplot()
    t = np.arange(len(states)) * tau
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    panels = [(states[:, P], 'position to goal [m]', ('x', 'y', 'z')),
              (states[:, V], 'velocity [m/s]', ('vx', 'vy', 'vz')),
              (np.degrees(states[:, ETA]), 'load angle [deg]', ('phi', 'theta'))]
    for ax, (data, label, names) in zip(axes, panels):
        for column, name in zip(data.T, names):
            ax.plot(t, column, label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper right', fontsize=8)
    for column, name in zip(np.asarray(actions).T, ('ax', 'ay', 'az')):
        axes[3].step(t[:-1], column, where='post', label=name)
    axes[3].set_ylabel('acceleration [m/s$^2$]')
    axes[3].set_xlabel('time [s]')
    axes[3].grid(True, alpha=0.3)
    axes[3].legend(loc='upper right', fontsize=8)
    fig.suptitle(title)
    _save(fig, path)


def plot_convergence(path: str | Path, histories: np.ndarray, title: str,
                     features: str = 'paper') -> None:
    """|psi| over iterations, mean +- 2 std over trials (the paper's Fig. 4), and each
    component's mean magnitude on a log scale. ``histories`` has shape
    (trials, iterations + 1, k), k = 4 (paper features) or 13 (coupled)."""
    plt = _pyplot()
    norms = np.linalg.norm(histories, axis=-1)
    mean, std = norms.mean(axis=0), norms.std(axis=0)
    k = np.arange(norms.shape[1])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    ax1.plot(k, mean, label='mean')
    ax1.fill_between(k, mean - 2 * std, mean + 2 * std, alpha=0.3, label='mean +- 2 std')
    ax1.set_xlabel('iteration')
    ax1.set_ylabel('|psi|')
    ax1.set_title(f'{title}: |psi| over {histories.shape[0]} trials')
    ax1.legend()
    ax1.grid(True, alpha=0.3)
    if features == 'coupled':
        from ..planning.coupled_value import COUPLED_FEATURES
        names = [f'psi{j + 1} ({n})' for j, n in enumerate(COUPLED_FEATURES)]
    else:
        names = ['psi1 (|p|^2)', 'psi2 (|v|^2)', 'psi3 (|eta|^2)', 'psi4 (|eta_dot|^2)']
    for j, name in enumerate(names):
        ax2.semilogy(k[1:], np.abs(histories[:, 1:, j].mean(axis=0)), label=name)
    final = np.abs(histories[:, -1].mean(axis=0))
    if np.any(final > 0):  # the first iterates' near-zero cross terms would set the scale
        ax2.set_ylim(bottom=0.1 * final[final > 0].min())
    ax2.set_xlabel('iteration')
    ax2.set_ylabel('|psi_i| (mean over trials)')
    ax2.set_title('components')
    ax2.legend(fontsize=7 if len(names) > 4 else 8, ncol=2 if len(names) > 4 else 1)
    ax2.grid(True, alpha=0.3, which='both')
    _save(fig, path)


def plot_methods(path: str | Path, runs, tau: float, title: str) -> None:
    """Speed and swing over time of several methods, with the hold shaded (Fig. 6)."""
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for run in runs:
        states = np.concatenate([run.states, run.held[1:]])
        t = np.arange(len(states)) * tau
        ax1.plot(t, np.linalg.norm(states[:, V], axis=1), label=run.name)
        ax2.plot(t, swing_deg(states), label=run.name)
    end = len(runs[0].actions) * tau
    for ax in (ax1, ax2):
        ax.axvspan(end, end + (len(runs[0].held) - 1) * tau, color='0.9', label='_hold')
        ax.grid(True, alpha=0.3)
    ax1.set_ylabel('speed [m/s]')
    ax2.set_ylabel('swing |eta| [deg]')
    ax2.set_xlabel('time [s] (shaded: holding position after the trajectory)')
    ax1.legend(fontsize=8)
    ax1.set_title(title)
    _save(fig, path)


def plot_trials(path: str | Path, result, title: str) -> None:
    """Vehicle position and load swing of every trial's trajectory (Fig. 5)."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for n in range(result.states.shape[1]):
        states, _ = result.trajectory(n)
        t = np.arange(len(states)) * result.tau
        for k, ax in enumerate(axes.flat[:3]):
            ax.plot(t, states[:, k], lw=0.6, alpha=0.5, color='C0')
        axes[1, 1].plot(t, swing_deg(states), lw=0.6, alpha=0.5, color='C3')
    for ax, label in zip(axes.flat, ('x to goal [m]', 'y to goal [m]', 'z to goal [m]',
                                     'load swing |eta| [deg]')):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel('time [s]')
    fig.suptitle(title)
    _save(fig, path)


def plot_mission(path: str | Path, segments, start, title: str,
                 cable_length: float = CABLE_LENGTH_M) -> None:
    """3D path of vehicle and load over a multi-waypoint mission (cable length [m])."""
    plt = _pyplot()
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection='3d')
    for k, seg in enumerate(segments):
        s = seg['states']
        load = s[:, P] + load_offset(s[:, ETA], cable_length)
        ax.plot(s[:, 0], s[:, 1], s[:, 2], color='C0', lw=1.2,
                label='vehicle' if k == 0 else None)
        ax.plot(load[:, 0], load[:, 1], load[:, 2], color='C3', lw=0.8, alpha=0.7,
                label='load' if k == 0 else None)
        ax.scatter(*seg['goal'], color='k', s=15)
        ax.text(*seg['goal'], f" {seg['segment']}", fontsize=8)
    ax.scatter(*start, color='g', s=30, label='start')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_zlabel('z [m]')
    ax.set_title(title)
    ax.legend()
    _save(fig, path)


def plot_flight_comparison(path: str | Path, comparison, title: str) -> None:
    """Vehicle x, y, z and load phi, theta over time: flown, predicted, cubic, DP (Fig. 9),
    and the node's swing estimate where the log has one."""
    plt = _pyplot()
    fig, axes = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    styles = {'flown': dict(color='k', lw=1.6), 'predicted': dict(color='C0', lw=1.2),
              'estimate': dict(color='C3', lw=1.0, ls=':'),
              'cubic': dict(color='C1', lw=1.0, ls='--'), 'dp': dict(color='C2', lw=1.0,
                                                                      ls='--')}
    labels = ('x [m]', 'y [m]', 'z [m]', 'phi [deg]', 'theta [deg]')
    for name, series in comparison.series.items():
        data = np.column_stack([series.position, np.degrees(series.eta)])
        for k, ax in enumerate(axes):
            ax.plot(series.t, data[:, k], label=name, **styles.get(name, {}))
    duration = comparison.summary['plan_duration_s']
    for ax, label in zip(axes, labels):
        ax.set_ylabel(label)
        ax.axvline(duration, color='0.6', lw=0.8)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, ncol=4)
    axes[-1].set_xlabel('time since the plan started [s] (grey line: end of the plan)')
    fig.suptitle(title)
    _save(fig, path, dpi=100)
