"""The coupled value function: per-axis quadratic forms with cross terms.

The paper's features are the squared norms of p, v, eta and eta_dot; they cannot say that a load
swinging *towards* the goal is better than one swinging away, which is what lets a controller
damp the swing while it moves. The coupled features keep every product of one axis' motion
with its own swing. Each horizontal axis has four coordinates, the same physics on both::

    x axis: (x, v_x, theta, theta_dot)      y axis: (y, v_y, phi, phi_dot)

(``theta'' ~ -(a_x + g theta) / L`` and ``phi'' ~ -(a_y + g phi) / L``), and the vertical
axis has two, ``(z, v_z)``. The 13 features (state in SI units, angles in radians) are the 10
monomials of the horizontal coordinates, summed over the two axes, then the vertical three::

    p^2, v^2, e^2, r^2, p v, p e, p r, v e, v r, e r,   z^2, v_z^2, z v_z

so ``V(s) = psi . F(s) = s^T W s`` with a symmetric 10x10 ``W`` that is the same quadratic form
on both horizontal axes. ``V`` has its unique maximum at the goal iff ``W`` is negative
definite (both the 4x4 horizontal block and the 2x2 vertical block), the counterpart of the
paper's Proposition A.1, and that is checked wherever a coupled psi is loaded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .value import PsiFileError

__all__ = ['COUPLED_FEATURES', 'coupled_features', 'coupled_weight_matrix', 'CoupledValue',
           'check_coupled_psi', 'N_COUPLED', 'QuadraticReward', 'fit_negative_definite']

#: State indices of each horizontal axis' (p, v, swing angle, swing rate) and the vertical's.
X_AXIS, Y_AXIS, Z_AXIS = (0, 3, 7, 9), (1, 4, 6, 8), (2, 5)
_HORIZONTAL_PAIRS = ((0, 0), (1, 1), (2, 2), (3, 3), (0, 1), (0, 2), (0, 3), (1, 2), (1, 3),
                     (2, 3))
_VERTICAL_PAIRS = ((0, 0), (1, 1), (0, 1))
COUPLED_FEATURES = ('p^2', 'v^2', 'e^2', 'r^2', 'p v', 'p e', 'p r', 'v e', 'v r', 'e r',
                    'z^2', 'v_z^2', 'z v_z')
N_COUPLED = len(COUPLED_FEATURES)


def coupled_features(states: np.ndarray) -> np.ndarray:
    """The 13 coupled features, shape (..., 13), of states (..., 10)."""
    s = np.asarray(states, float)
    cols = [s[..., X_AXIS[i]] * s[..., X_AXIS[j]] + s[..., Y_AXIS[i]] * s[..., Y_AXIS[j]]
            for i, j in _HORIZONTAL_PAIRS]
    cols += [s[..., Z_AXIS[i]] * s[..., Z_AXIS[j]] for i, j in _VERTICAL_PAIRS]
    return np.stack(cols, axis=-1)


def _blocks(psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The horizontal (4x4) and vertical (2x2) symmetric blocks of ``W``."""
    h = np.zeros((4, 4))
    for k, (i, j) in enumerate(_HORIZONTAL_PAIRS):
        h[i, j] = h[j, i] = psi[k] if i == j else 0.5 * psi[k]
    v = np.zeros((2, 2))
    for k, (i, j) in enumerate(_VERTICAL_PAIRS):
        v[i, j] = v[j, i] = psi[10 + k] if i == j else 0.5 * psi[10 + k]
    return h, v


def coupled_weight_matrix(psi) -> np.ndarray:
    """``W`` (10, 10) with ``psi . F(s) == s^T W s``."""
    psi = np.asarray(psi, float)
    h, v = _blocks(psi)
    w = np.zeros((10, 10))
    for axis in (X_AXIS, Y_AXIS):
        w[np.ix_(axis, axis)] = h
    w[np.ix_(Z_AXIS, Z_AXIS)] = v
    return w


def check_coupled_psi(psi, where: str) -> np.ndarray:
    """A coupled psi (13,) as floats; raises :class:`PsiFileError` unless ``W`` is negative
    definite."""
    try:
        arr = np.asarray(psi, dtype=float)
    except (TypeError, ValueError):
        raise PsiFileError(f'{where}: a coupled psi must be {N_COUPLED} numbers') from None
    if arr.shape != (N_COUPLED,):
        raise PsiFileError(f'{where}: a coupled psi must have {N_COUPLED} components, '
                           f'got {arr.size}')
    for i, value in enumerate(arr):
        if not math.isfinite(value):
            raise PsiFileError(f'{where}: psi[{i}] ({COUPLED_FEATURES[i]}) is {value}, '
                               'not a finite number')
    for name, block in zip(('horizontal', 'vertical'), _blocks(arr)):
        top = float(np.max(np.linalg.eigvalsh(block)))
        if top >= 0.0:
            raise PsiFileError(
                f'{where}: the {name} quadratic form is not negative definite (largest '
                f'eigenvalue {top:g}); the value function would have no maximum at the goal')
    return arr


class CoupledValue:
    """``V(s) = psi . F(s) = s^T W s`` over the 13 coupled features (``W`` checked negative
    definite)."""

    n_features = N_COUPLED
    kind = 'coupled'

    def __init__(self, psi, source: str = 'psi') -> None:
        self.psi = check_coupled_psi(psi, source)
        self.source = source
        self._finish()

    @classmethod
    def unchecked(cls, psi) -> 'CoupledValue':
        """A coupled value of any finite psi, for learning's intermediate iterates."""
        obj = cls.__new__(cls)
        obj.psi = np.asarray(psi, dtype=float).reshape(N_COUPLED)
        obj.source = 'iterate'
        obj._finish()
        return obj

    def _finish(self) -> None:
        self.weight_matrix = coupled_weight_matrix(self.psi)
        rows, cols = np.nonzero(self.weight_matrix)
        self.weight_terms = [(int(i), int(j), float(self.weight_matrix[i, j]))
                             for i, j in zip(rows, cols)]

    @property
    def negative_definite(self) -> bool:
        return all(np.max(np.linalg.eigvalsh(b)) < 0 for b in _blocks(self.psi))

    def __call__(self, states: np.ndarray) -> np.ndarray:
        return coupled_features(states) @ self.psi

    def __repr__(self) -> str:
        return f'CoupledValue(psi={self.psi.tolist()})'


@dataclass(frozen=True)
class QuadraticReward:
    """``R(s) = -(w_p |p_xy|^2 + w_v |v_xy|^2 + w_e |eta|^2 + w_r |eta_dot|^2 + w_z z^2
    + w_vz v_z^2)``, state in SI units and radians: the reward of the coupled value function.

    A quadratic reward keeps the value exactly representable by the coupled features where
    the actions do not saturate, so value iteration converges to the discounted optimum of the
    linearized problem there.
    """

    position: float = 1.0
    velocity: float = 1.0
    swing: float = 10.0
    swing_rate: float = 10.0
    vertical_position: float = 10.0
    vertical_velocity: float = 10.0

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f'reward.{name} = {value!r} must be a number >= 0')

    def __call__(self, states: np.ndarray) -> np.ndarray:
        s = np.asarray(states, float)
        return -(self.position * np.sum(s[..., 0:2] ** 2, axis=-1)
                 + self.velocity * np.sum(s[..., 3:5] ** 2, axis=-1)
                 + self.swing * np.sum(s[..., 6:8] ** 2, axis=-1)
                 + self.swing_rate * np.sum(s[..., 8:10] ** 2, axis=-1)
                 + self.vertical_position * s[..., 2] ** 2
                 + self.vertical_velocity * s[..., 5] ** 2)


_TRI4 = [(i, j) for i in range(4) for j in range(i + 1)]
_TRI2 = [(i, j) for i in range(2) for j in range(i + 1)]


def _psi_of_factors(x: np.ndarray) -> np.ndarray:
    """psi of ``W = -(L L^T)`` per block, from the lower-triangular factors' entries (13)."""
    low4, low2 = np.zeros((4, 4)), np.zeros((2, 2))
    for n, (i, j) in enumerate(_TRI4):
        low4[i, j] = x[n]
    for n, (i, j) in enumerate(_TRI2):
        low2[i, j] = x[10 + n]
    h, v = -(low4 @ low4.T), -(low2 @ low2.T)
    return np.array([h[i, j] * (1.0 if i == j else 2.0) for i, j in _HORIZONTAL_PAIRS]
                    + [v[i, j] * (1.0 if i == j else 2.0) for i, j in _VERTICAL_PAIRS])


def _factors_of_psi(psi: np.ndarray) -> np.ndarray:
    h, v = _blocks(psi)
    try:
        low4, low2 = np.linalg.cholesky(-h), np.linalg.cholesky(-v)
    except np.linalg.LinAlgError:
        low4, low2 = np.eye(4), np.eye(2)
    return np.array([low4[i, j] for i, j in _TRI4] + [low2[i, j] for i, j in _TRI2])


def fit_negative_definite(F: np.ndarray, y: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """Least-squares coupled psi (13,) of targets ``y`` (n,) on features ``F`` (n, 13) with
    both quadratic forms negative semidefinite (the counterpart of the paper's psi <= 0).

    Parametrized by Cholesky factors, ``W = -L L^T``, and solved by Levenberg-Marquardt from
    ``previous`` (the last iterate), so each value-iteration step starts where the last ended.
    """
    # Imported here: only learning fits, and every planner node would otherwise load
    # scipy.optimize at start-up for nothing.
    from scipy.optimize import least_squares

    x0 = _factors_of_psi(previous) if np.any(previous) else _factors_of_psi(
        -np.array([1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1, 0], float))
    scale = float(np.std(y)) or 1.0
    result = least_squares(lambda x: (F @ _psi_of_factors(x) - y) / scale, x0, method='lm')
    return _psi_of_factors(result.x)
