"""Where the ground penalty's threshold lies, from the paper's own published psi.

The reward's ``r3 = -a2 where z < ground_z`` is the only part of the reward whose reference
the paper leaves open. Learning turns it into the ratios of psi (the value function has no
constant feature, so the fit spreads the penalty over the features). This learns a few 3D
trials for each threshold, and for comparison for a few penalties ``a2`` at ``ground_z = 0``,
and prints how far the learned psi ratios lie from the paper's published mean psi, read in the
order (|p|^2, |eta|^2, |v|^2, |eta_dot|^2) (docs/method.md), and the maximum swing from
(-2,-2,1) with the trials' mean psi.

    python bench/ground_threshold.py [--trials 4]
"""

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swingfree_core.dynamics.models import PaperModel  # noqa: E402
from swingfree_core.dynamics.state import make_state  # noqa: E402
from swingfree_core.planning.greedy import FINE_GRID, GreedyPlanner  # noqa: E402
from swingfree_core.planning.learning import TrainingConfig, run_trial, with_overrides  # noqa: E402
from swingfree_core.planning.rollout import rollout  # noqa: E402
from swingfree_core.planning.value import Reward, ValueFunction  # noqa: E402

BASE = TrainingConfig.from_yaml(Path(__file__).resolve().parents[1] / 'params/train_3d.yaml')
# The paper's mean psi as printed (-86290, -350350, -1430, -1160), put in our feature order.
PAPER = np.array([86290.0, 1430.0, 350350.0, 1160.0])
GROUND_Z = (-0.1, 0.0, 0.05, 0.08, 0.10, 0.11, 0.12, 0.15)
PENALTIES = (12000.0, 13000.0, 14000.0)


def job(args):
    ground_z, penalty, seed = args
    reward = Reward(ground_z=ground_z, ground_penalty=penalty)
    return args, run_trial(with_overrides(BASE, reward=reward), seed).psi


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=4)
    args = parser.parse_args()
    variants = [(z, 10000.0) for z in GROUND_Z] + [(0.0, a2) for a2 in PENALTIES]
    jobs = [(z, a2, 100 + seed) for z, a2 in variants for seed in range(args.trials)]
    psi = {}
    with ProcessPoolExecutor(2) as pool:
        for (z, a2, _), p in pool.map(job, jobs):
            psi.setdefault((z, a2), []).append(p)
    target = PAPER / PAPER[0]
    for (z, a2), trials in psi.items():
        mean = np.mean(trials, axis=0)
        ratios = mean / mean[0]
        error = np.log(ratios[1:] / target[1:])
        run = rollout(GreedyPlanner(ValueFunction(mean), FINE_GRID), PaperModel(),
                      make_state((-2.0, -2.0, 1.0))[None])
        print(json.dumps({
            'ground_z_m': z, 'ground_penalty': a2, 'trials': len(trials),
            'psi_ratios': ratios.round(4).tolist(),
            'ratio_error_vs_paper_pct': (100 * np.expm1(error)).round(1).tolist(),
            'rms_log_error_pct': round(float(100 * np.sqrt(np.mean(error ** 2))), 1),
            'max_swing_deg': round(float(run.max_swing_deg()[0]), 2),
            'arrival_s': float(run.arrival_time[0])}), flush=True)


if __name__ == '__main__':
    main()
