"""Features, reward and the linear value function ``V(s) = psi . F(s)``.

Features (state in SI units, angles in radians, see :mod:`swingfree_core.model`)::

    F(s) = (|p|^2, |v|^2, |eta|^2, |eta_dot|^2)

Proposition A.1 of the paper: ``V`` has its unique maximum at the goal iff every ``psi_i < 0``,
so a psi with a non-negative component is refused wherever it is loaded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .model import ETA, ETA_DOT, P, V

__all__ = ['features', 'Reward', 'ValueFunction', 'PsiBatch', 'PsiFileError', 'load_psi',
           'load_psi_file', 'save_psi_file', 'BLOCK_OF_COMPONENT']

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


class PsiFileError(ValueError):
    """A psi file or psi vector that cannot be used; the message is one line for the user."""


def _check_psi(psi, where: str) -> np.ndarray:
    try:
        arr = np.asarray(psi, dtype=float)
    except (TypeError, ValueError):
        raise PsiFileError(f'{where}: psi must be 4 numbers, got {psi!r}') from None
    if arr.shape != (4,):
        raise PsiFileError(f'{where}: psi must have 4 components, got {arr.size}: {psi!r}')
    for i, value in enumerate(arr):
        if not math.isfinite(value):
            raise PsiFileError(f'{where}: psi[{i}] is {value}, not a finite number')
        if value >= 0.0:
            raise PsiFileError(
                f'{where}: psi[{i}] = {value:g} >= 0; every component must be negative '
                '(Proposition A.1), otherwise the value function has no maximum at the goal')
    return arr


class ValueFunction:
    """``V(s) = psi . F(s)`` with every ``psi_i < 0`` (checked)."""

    def __init__(self, psi, source: str = 'psi') -> None:
        self.psi = _check_psi(psi, source)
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
            _check_psi(row, f'{source}[{k}]')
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


def load_psi(path: str | Path) -> dict:
    """Read and check a psi file. Returns ``{'mean': (4,), 'trials': (n, 4), 'meta': dict}``.

    Raises :class:`PsiFileError` with a one-line message naming the file and the offending
    value for a missing file, bad YAML, a wrong length, NaN or a non-negative component.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise PsiFileError(f'{path}: psi file not found') from None
    except OSError as exc:
        raise PsiFileError(f'{path}: cannot read psi file: {exc.strerror}') from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark is not None else ''
        raise PsiFileError(f'{path}: not valid YAML{where}') from None
    if not isinstance(doc, dict) or 'psi' not in doc:
        raise PsiFileError(f"{path}: expected a mapping with a 'psi' key")
    psi = doc['psi']
    if isinstance(psi, dict):
        if 'mean' not in psi:
            raise PsiFileError(f"{path}: 'psi' needs a 'mean' entry")
        mean = _check_psi(psi['mean'], f'{path}: psi.mean')
        trials_raw = psi.get('trials') or []
        if not isinstance(trials_raw, list):
            raise PsiFileError(f'{path}: psi.trials must be a list of 4-vectors')
        trials = [_check_psi(t, f'{path}: psi.trials[{k}]') for k, t in enumerate(trials_raw)]
    else:
        mean = _check_psi(psi, f'{path}: psi')
        trials = []
    meta = {k: v for k, v in doc.items() if k != 'psi'}
    return {'mean': mean, 'trials': np.array(trials).reshape(-1, 4), 'meta': meta}


def load_psi_file(path: str | Path, trial: int | str = 'mean') -> ValueFunction:
    """The value function of one trial (an int) or of the mean (``'mean'``) of a psi file."""
    data = load_psi(path)
    if trial in ('mean', None):
        return ValueFunction(data['mean'], f'{path}: mean')
    try:
        k = int(trial)
    except (TypeError, ValueError):
        raise PsiFileError(f"{path}: trial must be 'mean' or an integer, got {trial!r}") from None
    n = len(data['trials'])
    if not 0 <= k < n:
        raise PsiFileError(f'{path}: trial {k} does not exist (the file has {n} trials)')
    return ValueFunction(data['trials'][k], f'{path}: trial {k}')


def save_psi_file(path: str | Path, mean: np.ndarray, trials: np.ndarray, meta: dict) -> None:
    """Write a psi file (YAML): ``psi.mean``, ``psi.trials`` and the provenance in ``meta``."""
    doc = dict(meta)
    doc['psi'] = {'mean': [float(x) for x in mean],
                  'trials': [[float(x) for x in t] for t in np.asarray(trials)]}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(yaml.safe_dump(doc, sort_keys=False, width=99))
