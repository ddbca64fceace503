"""Features, reward and the linear value function ``V(s) = psi . F(s)``.

Features (state in SI units, angles in radians, see :mod:`swingfree_core.model`)::

    F(s) = (|p|^2, |v|^2, |eta|^2, |eta_dot|^2)

Proposition A.1 of the paper: ``V`` has its unique maximum at the goal iff every ``psi_i < 0``,
so a psi with a non-negative component is refused wherever it is loaded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..dynamics.state import ETA, ETA_DOT, P, V
from ..errors import ConfigError

__all__ = ['features', 'Reward', 'ValueFunction', 'PsiBatch', 'PsiFileError', 'check_psi',
           'BLOCK_OF_COMPONENT']

PSI_MIN_MAGNITUDE, PSI_MAX_MAGNITUDE = 1e-9, 1e15

# Which feature (psi index) each of the 10 state components belongs to.
BLOCK_OF_COMPONENT = np.array([0, 0, 0, 1, 1, 1, 2, 2, 3, 3])


def features(states: np.ndarray) -> np.ndarray:
    """Squared norms of the four state blocks, shape (..., 4), from states (..., 10)."""
    s = np.asarray(states, float)
    return np.stack([np.einsum('...i,...i->...', s[..., b], s[..., b])
                     for b in (P, V, ETA, ETA_DOT)], axis=-1)


@dataclass(frozen=True)
class Reward:
    """``R(s) = c1 r1 + c2 r2 + c3 r3`` (the paper's reward; r2 as reconstructed).

    * ``r1 = -|p|^2``
    * ``r2 = a1`` if ``|F(s)| < eps`` else ``-|eta|^2``
    * ``r3 = -a2`` where ``z < ground_z``: below the ground, with ``z`` relative to the goal

    Attributes
    ----------
    weights : (c1, c2, c3)
    equilibrium_bonus : a1
    ground_penalty : a2
    equilibrium_radius : eps, on the Euclidean norm of F(s) (mixed units, as in the paper)
    ground_z : height [m] of the penalty's threshold relative to the goal. The paper leaves it
        open; 0.11 m is the value under which learning reproduces the paper's published psi
        (docs/method.md, "The ground penalty").
    """

    weights: tuple[float, float, float] = (10000.0, 750.0, 1.0)
    equilibrium_bonus: float = 14.0
    ground_penalty: float = 10000.0
    equilibrium_radius: float = 0.05
    ground_z: float = 0.11

    def __call__(self, states: np.ndarray) -> np.ndarray:
        """Reward of each state, shape (...,)."""
        s = np.asarray(states, float)
        f = features(s)
        r1 = -f[..., 0]
        at_rest = np.linalg.norm(f, axis=-1) < self.equilibrium_radius
        r2 = np.where(at_rest, self.equilibrium_bonus, -f[..., 2])
        r3 = np.where(s[..., 2] < self.ground_z, -self.ground_penalty, 0.0)
        c1, c2, c3 = self.weights
        return c1 * r1 + c2 * r2 + c3 * r3


class PsiFileError(ConfigError):
    """A psi file or psi vector that cannot be used; the message is one line for the user."""


def _short(value, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + '...'


def check_psi(psi, where: str) -> np.ndarray:
    try:
        arr = np.asarray(psi, dtype=float)
    except (TypeError, ValueError):
        raise PsiFileError(f'{where}: psi must be 4 numbers, got {_short(psi)}') from None
    if arr.shape != (4,):
        raise PsiFileError(f'{where}: psi must have 4 components, got {arr.size}: '
                           f'{_short(psi)}')
    for i, value in enumerate(arr):
        if not math.isfinite(value):
            raise PsiFileError(f'{where}: psi[{i}] is {value}, not a finite number')
        if value >= 0.0:
            raise PsiFileError(
                f'{where}: psi[{i}] = {value:g} >= 0; every component must be negative '
                '(Proposition A.1), otherwise the value function has no maximum at the goal')
        if not PSI_MIN_MAGNITUDE <= -value <= PSI_MAX_MAGNITUDE:
            # The greedy action depends on psi's ratios only, but the exact argmax divides by
            # its components: magnitudes near under- or overflow make it meaningless.
            raise PsiFileError(
                f'{where}: psi[{i}] = {value:g}: each |psi_i| must be from '
                f'{PSI_MIN_MAGNITUDE:g} to {PSI_MAX_MAGNITUDE:g}')
    return arr


class ValueFunction:
    """``V(s) = psi . F(s)`` with every ``psi_i < 0`` (checked)."""

    n_features = 4
    kind = 'paper'

    def __init__(self, psi, source: str = 'psi') -> None:
        self.psi = check_psi(psi, source)
        self.source = source

    @classmethod
    def unchecked(cls, psi) -> 'ValueFunction':
        """A value function of any finite psi, for learning's intermediate iterates."""
        obj = cls.__new__(cls)
        obj.psi = np.asarray(psi, dtype=float).reshape(4)
        obj.source = 'iterate'
        return obj

    @property
    def component_weights(self) -> np.ndarray:
        """psi spread over the 10 state components, shape (10,): ``V = sum w_j s_j^2``."""
        return self.psi[BLOCK_OF_COMPONENT]

    @property
    def weight_terms(self) -> list[tuple[int, int, float]]:
        """``V = sum w s_i s_j`` as ``(i, j, w)`` triples (diagonal only), plain floats."""
        return [(j, j, float(w)) for j, w in enumerate(self.component_weights)]

    def __call__(self, states: np.ndarray) -> np.ndarray:
        return features(states) @ self.psi

    def __repr__(self) -> str:
        return f'ValueFunction(psi={self.psi.tolist()})'


class PsiBatch:
    """One value function per trajectory of a batch: psi (N, 4), every component < 0.

    Used to fly many learned psi side by side (one trial each) in one vectorized rollout.
    """

    def __init__(self, psi, source: str = 'psi batch') -> None:
        psi = np.asarray(psi, dtype=float)
        if psi.ndim != 2 or psi.shape[1] != 4:
            raise PsiFileError(f'{source}: a psi batch must have shape (N, 4), got {psi.shape}')
        for k, row in enumerate(psi):
            check_psi(row, f'{source}[{k}]')
        self.psi = psi
        self.source = source

    def take(self, rows: np.ndarray) -> 'PsiBatch':
        out = PsiBatch.__new__(PsiBatch)
        out.psi, out.source = self.psi[rows], self.source
        return out

    @property
    def component_weights(self) -> np.ndarray:
        """(N, 10) weights, see :attr:`ValueFunction.component_weights`."""
        return self.psi[:, BLOCK_OF_COMPONENT]

    def __call__(self, states: np.ndarray) -> np.ndarray:
        """Values (N, ...) of states (N, ..., 10), row n under psi n."""
        f = features(states)
        return np.einsum('n...i,ni->n...', f, self.psi)

    def __len__(self) -> int:
        return len(self.psi)
