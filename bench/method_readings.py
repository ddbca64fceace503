"""The evidence behind docs/method.md: learning and planning under alternative readings.

For each reading, a few AVI trials (3D configuration, 1000 iterations), then the greedy
planner from (-2,-2,1) on the paper model with the trial's psi. Prints one JSON line per
reading. Usage: python bench/method_readings.py [--trials 4]
"""

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swingfree_core.dynamics.models import PaperModel  # noqa: E402
from swingfree_core.dynamics.state import (
    make_state,  # noqa: E402
    swing_deg,  # noqa: E402
)
from swingfree_core.planning.greedy import GreedyPlanner  # noqa: E402
from swingfree_core.planning.learning import TrainingConfig, run_trial, with_overrides  # noqa: E402
from swingfree_core.planning.rollout import rollout  # noqa: E402
from swingfree_core.planning.value import Reward, ValueFunction  # noqa: E402

BASE = TrainingConfig.from_yaml(Path(__file__).resolve().parents[1] / 'params/train_3d.yaml')
DEG = np.pi / 180
RATE_DEG = dict(box_min=BASE.box_min[:8] + (-10 * DEG, -10 * DEG),
                box_max=BASE.box_max[:8] + (10 * DEG, 10 * DEG))
READINGS = {
    'literal: rates in deg/s, 200 samples, plain least squares':
        dict(RATE_DEG, samples_initial=200, samples_growth=0.0, fit='unconstrained'),
    'rates in deg/s, 2000 samples, plain least squares':
        dict(RATE_DEG, samples_initial=2000, samples_growth=0.0, fit='unconstrained'),
    'rates in deg/s, psi <= 0 fit': dict(RATE_DEG, fit='nonpositive'),
    'rates in rad/s, plain least squares': dict(fit='unconstrained'),
    'rates in rad/s, psi <= 0 fit (shipped: ground_z = 0.11 m)': dict(),
    'shipped, last iterate instead of tail mean': dict(tail_fraction=0.001),
    'shipped, but ground_z = 0 (the ground at the goal)': dict(reward=Reward(ground_z=0.0)),
    'shipped, but ground_z = -1 m (z absolute, goal 1 m up: never fires)':
        dict(reward=Reward(ground_z=-1.0)),
    'shipped, but ground_z = -0.1 m': dict(reward=Reward(ground_z=-0.1)),
    'shipped, but ground_z = 0 and a2 = 12000': dict(reward=Reward(ground_z=0.0,
                                                                   ground_penalty=12000.0)),
}


def job(args):
    name, seed = args
    result = run_trial(with_overrides(BASE, **READINGS[name]), seed)
    history = result.history
    out = {'reading': name, 'seed': seed, 'psi': result.psi.round(1).tolist(),
           'any_iterate_positive': bool((history[1:] > 0).any()),
           'max_abs_psi': float(np.abs(history).max())}
    if np.all(result.psi < 0) and np.all(np.isfinite(result.psi)):
        r = rollout(GreedyPlanner(ValueFunction(result.psi)), PaperModel(),
                    make_state((-2.0, -2.0, 1.0))[None])
        states, _ = r.trajectory(0)
        out.update(reached=bool(r.reached[0]), arrival_s=float(r.arrival_time[0]),
                   max_swing_deg=round(float(swing_deg(states).max()), 2))
    else:
        out.update(reached=False, note='psi has a component >= 0: refused')
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=4)
    args = parser.parse_args()
    jobs = [(name, seed) for name in READINGS for seed in range(args.trials)]
    with ProcessPoolExecutor(2) as pool:
        for out in pool.map(job, jobs):
            print(json.dumps(out), flush=True)


if __name__ == '__main__':
    main()
