"""Writing learned psi with its provenance and the per-trial sign check."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .. import __version__
from .learning import TrainingConfig, TrialResult
from .psi_file import save_psi_file

__all__ = ['save_training']


def save_training(path: Path, config: TrainingConfig, results: list[TrialResult], args) -> dict:
    """Save all trials' psi and their mean; return a summary (JSON-ready)."""
    psis = np.array([r.psi for r in results])
    negative = np.all(psis < 0, axis=1)
    mean = psis.mean(axis=0)
    command = 'swingfree ' + ' '.join(sys.argv[1:]) if sys.argv[1:] else 'swingfree train'
    meta = {
        'config': config.name,
        'command': command,
        'seed': int(args.seed),
        'trials': len(results),
        'iterations': config.iterations,
        'version': __version__,
        'units': 'psi multiplies (|p|^2 [m^2], |v|^2 [m^2/s^2], |eta|^2 [rad^2], '
                 '|eta_dot|^2 [rad^2/s^2])',
        'trials_all_negative': int(negative.sum()),
    }
    save_psi_file(path, mean, psis, meta)
    return {'out': str(path), 'trials': len(results), 'mean': [round(float(x), 3) for x in mean],
            'trials_all_negative': int(negative.sum()),
            'psi_std': [round(float(x), 3) for x in psis.std(axis=0)]}
