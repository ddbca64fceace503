"""From (-20,-20,15): the coupled planner with a 15 deg budget and its 1.2 s settle against
the paper preset, and with a 12 s minimum-time approach (``min_time_s: 12``, as in
``params/planner_min_time.yaml``), over noisy-simulator trials (each its own noise seed),
and once on the paper and pendulum models. Reached share, arrival time and max swing.

    python bench/far_start_noisy.py [--trials 100]
"""

import argparse
import json
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.models import make_model
from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.planning.greedy import GreedyPlanner, rollout
from swingfree_core.planning.psi_file import load_psi_file

PARAMS = Path(__file__).resolve().parents[1] / 'params'


def fly(value, budget, horizon, settle, planning_model, min_time, simulator, seed):
    planner = GreedyPlanner(value, model=make_planning_model(planning_model),
                            max_swing_deg=budget, goal_horizon_m=horizon, settle_s=settle,
                            min_time_s=min_time)
    start = np.zeros((1, 10))
    start[0, :3] = (-20.0, -20.0, 15.0)
    result = rollout(planner, make_model(simulator, seed=seed), start)
    return bool(result.reached[0]), float(result.arrival_time[0]), \
        float(result.max_swing_deg()[0])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--trials', type=int, default=100)
    args = ap.parse_args()
    coupled = load_psi_file(PARAMS / 'psi_coupled.yaml')
    cases = {'paper preset': (load_psi_file(PARAMS / 'psi_3d.yaml'), 0.0, 0.0, 0.0, 'paper', 0.0),
             'coupled, 15 deg, 1.2 s settle': (coupled, 15.0, 0.0, 1.2, 'paper', 0.0),
             'coupled, 15 deg, 1.2 s settle, pendulum planning model':
                 (coupled, 15.0, 0.0, 1.2, 'pendulum', 0.0),
             'coupled, 15 deg, 1.2 s settle, 12 s minimum time':
                 (coupled, 15.0, 0.0, 1.2, 'paper', 12.0)}
    out = {}
    for name, (value, budget, horizon, settle, planning_model, min_time) in cases.items():
        runs = [fly(value, budget, horizon, settle, planning_model, min_time, 'noisy', seed)
                for seed in range(args.trials)]
        reached = [r for r in runs if r[0]]
        out[name] = {
            'noisy_trials': args.trials, 'noisy_reached_pct': 100.0 * len(reached) / len(runs),
            'noisy_arrival_s_mean': float(np.mean([r[1] for r in reached])) if reached else None,
            'noisy_max_swing_deg_mean': float(np.mean([r[2] for r in runs])),
            'noisy_max_swing_deg_worst': float(np.max([r[2] for r in runs])),
            **{f'{sim}_{key}': figure for sim in ('paper', 'pendulum') for key, figure in zip(
                ('reached', 'arrival_s', 'max_swing_deg'),
                fly(value, budget, horizon, settle, planning_model, min_time, sim, 0))}}
    print(json.dumps(out, indent=1))


if __name__ == '__main__':
    main()
