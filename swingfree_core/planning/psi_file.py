"""psi files (YAML): the learned value function of one load, with its provenance.

A file holds ``psi.mean``, ``psi.trials`` (one row per trial) and any metadata. ``features``
says which value function: ``paper`` (the default when absent; 4 components, each negative,
Proposition A.1) or ``coupled`` (13 components whose quadratic forms are negative definite,
:mod:`swingfree_core.planning.coupled_value`). Every psi read is checked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ..errors import ConfigError
from ..yaml_io import load_yaml
from .coupled_value import N_COUPLED, CoupledValue, check_coupled_psi
from .value import PsiFileError, ValueFunction, check_psi

__all__ = ['load_psi', 'load_psi_file', 'save_psi_file']


FEATURES = {'paper': (4, check_psi, ValueFunction), 'coupled': (N_COUPLED, check_coupled_psi,
                                                               CoupledValue)}


def load_psi(path: str | Path) -> dict:
    """Read and check a psi file. Returns ``{'mean': (k,), 'trials': (n, k), 'meta': dict,
    'features': 'paper' | 'coupled'}``.

    Raises :class:`PsiFileError` with a one-line message naming the file and the offending
    value for a missing file, bad YAML, a wrong length, NaN or a non-negative component.
    """
    path = Path(path)
    if not path.exists():
        raise PsiFileError(f'{path}: psi file not found')
    try:
        doc = load_yaml(path, 'psi file')
    except ConfigError as exc:
        raise PsiFileError(str(exc)) from None
    if not isinstance(doc, dict) or 'psi' not in doc:
        raise PsiFileError(f"{path}: expected a mapping with a 'psi' key")
    features = doc.get('features', 'paper')
    if features not in FEATURES:
        raise PsiFileError(f'{path}: features must be one of {sorted(FEATURES)}, got '
                           f'{features!r}')
    size, check, _ = FEATURES[features]
    psi = doc['psi']
    if isinstance(psi, dict):
        if 'mean' not in psi:
            raise PsiFileError(f"{path}: 'psi' needs a 'mean' entry")
        mean = check(psi['mean'], f'{path}: psi.mean')
        trials_raw = psi.get('trials') or []
        if not isinstance(trials_raw, list):
            raise PsiFileError(f'{path}: psi.trials must be a list of {size}-vectors')
        trials = [check(t, f'{path}: psi.trials[{k}]') for k, t in enumerate(trials_raw)]
    else:
        mean = check(psi, f'{path}: psi')
        trials = []
    meta = {k: v for k, v in doc.items() if k != 'psi'}
    return {'mean': mean, 'trials': np.array(trials).reshape(-1, size), 'meta': meta,
            'features': features}


def load_psi_file(path: str | Path, trial: int | str = 'mean') -> ValueFunction | CoupledValue:
    """The value function of one trial (an int) or of the mean (``'mean'``) of a psi file."""
    data = load_psi(path)
    value_class: type[ValueFunction] | type[CoupledValue] = FEATURES[data['features']][2]  # type: ignore[assignment]
    if trial in ('mean', None):
        return value_class(data['mean'], f'{path}: mean')
    try:
        k = int(trial)
    except (TypeError, ValueError):
        raise PsiFileError(f"{path}: trial must be 'mean' or an integer, got {trial!r}") from None
    n = len(data['trials'])
    if not 0 <= k < n:
        raise PsiFileError(f'{path}: trial {k} does not exist (the file has {n} trials)')
    return value_class(data['trials'][k], f'{path}: trial {k}')


def save_psi_file(path: str | Path, mean: np.ndarray, trials: np.ndarray, meta: dict) -> None:
    """Write a psi file (YAML): ``psi.mean``, ``psi.trials`` and the provenance in ``meta``."""
    doc = dict(meta)
    doc['psi'] = {'mean': [float(x) for x in mean],
                  'trials': [[float(x) for x in t] for t in np.asarray(trials)]}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(yaml.safe_dump(doc, sort_keys=False, width=99))
