"""Writing learned psi with its provenance and the per-trial sign check."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .. import __version__
from .coupled_value import COUPLED_FEATURES, CoupledValue
from .learning import TrainingConfig, TrialResult
from .psi_file import save_psi_file

__all__ = ['save_training']


def save_training(path: Path, config: TrainingConfig, results: list[TrialResult], args) -> dict:
    """Save all trials' psi and their mean; return a summary (JSON-ready)."""
    psis = np.array([r.psi for r in results])
    mean = psis.mean(axis=0)
    coupled = config.features == 'coupled'
    if coupled:
        negative = np.array([CoupledValue.unchecked(p).negative_definite for p in psis])
        check_key = 'trials_negative_definite'
        units = ('psi multiplies the coupled features ' + ', '.join(COUPLED_FEATURES)
                 + ' (p [m], v [m/s], e [rad], r [rad/s]; both horizontal axes summed)')
    else:
        negative = np.all(psis < 0, axis=1)
        check_key = 'trials_all_negative'
        units = ('psi multiplies (|p|^2 [m^2], |v|^2 [m^2/s^2], |eta|^2 [rad^2], '
                 '|eta_dot|^2 [rad^2/s^2])')
    command = 'swingfree ' + ' '.join(sys.argv[1:]) if sys.argv[1:] else 'swingfree train'
    meta = {
        **({'features': 'coupled'} if coupled else {}),
        'config': config.name,
        'command': command,
        'seed': int(args.seed),
        'trials': len(results),
        'iterations': config.iterations,
        'version': __version__,
        'units': units,
        check_key: int(negative.sum()),
    }
    save_psi_file(path, mean, psis, meta)
    return {'out': str(path), 'trials': len(results), 'mean': [round(float(x), 3) for x in mean],
            check_key: int(negative.sum()),
            'psi_std': [round(float(x), 3) for x in psis.std(axis=0)]}
