"""Figures (PNG, matplotlib's Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ['plot_trajectory', 'plot_convergence']


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def plot_trajectory(path: str | Path, states: np.ndarray, actions: np.ndarray, tau: float,
                    title: str = '') -> None:
    """Position, velocity, load angles and acceleration over time, one panel each."""
    plt = _pyplot()
    t = np.arange(len(states)) * tau
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    panels = [(states[:, 0:3], 'position to goal [m]', ('x', 'y', 'z')),
              (states[:, 3:6], 'velocity [m/s]', ('vx', 'vy', 'vz')),
              (np.degrees(states[:, 6:8]), 'load angle [deg]', ('phi', 'theta'))]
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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_convergence(path: str | Path, histories: np.ndarray, title: str) -> None:
    """|psi| over iterations, mean +- 2 std over trials (the paper's Fig. 4), and each
    component's mean on a log scale. ``histories`` has shape (trials, iterations + 1, 4)."""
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
    for j, name in enumerate(('psi1 (|p|^2)', 'psi2 (|v|^2)', 'psi3 (|eta|^2)',
                              'psi4 (|eta_dot|^2)')):
        ax2.semilogy(k[1:], -histories[:, 1:, j].mean(axis=0), label=name)
    ax2.set_xlabel('iteration')
    ax2.set_ylabel('-psi_i (mean over trials)')
    ax2.set_title('components')
    ax2.legend(fontsize=8)
    ax2.grid(True, alpha=0.3, which='both')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
