"""The reference governor's prediction horizon and the braking horizon, swept side by side:
for each pair, the coupled preset (1.2 s settle) from (-2,-2,1) under 8 deg on the paper
and pendulum models, from (-20,-20,15) under 15 deg on both and over noisy trials, and the
knocked starts of ``bench/budget_robustness.py`` under 5-15 deg.

    python bench/governor_sweep.py [--horizons 0.6 1 2 3] [--factors 10 14 20] [--noisy 100]
        [--first-seed 0]

Arrival [s] / max swing [deg]; noisy: how many arrived (of the seeds from ``--first-seed``)
and their mean arrival.
"""

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from budget_robustness import random_starts  # the knocked starts, this file's neighbour

from swingfree_core.dynamics.models import make_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning.aim import GoalAim
from swingfree_core.planning.governor import ReferenceGovernor
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout

COUPLED = load_psi_file(Path(__file__).resolve().parents[1] / 'params' / 'psi_coupled.yaml')
BUDGETS = (5.0, 8.0, 10.0, 15.0)


def fly(job) -> tuple[bool, float, float]:
    horizon_s, factor, budget, simulator, seed, start = job
    planner = GreedyPlanner(COUPLED, max_swing_deg=budget, settle_s=1.2)
    governor = ReferenceGovernor(COUPLED.weight_terms, planner.model, budget, horizon_s)
    planner.aim = GoalAim.of(0.0, budget, governor, factor if factor > 0 else math.inf)
    result = rollout(planner, make_model(simulator, seed=seed), np.asarray(start)[None])
    return (bool(result.reached[0]), round(float(result.arrival_time[0]), 2),
            round(float(result.max_swing_deg()[0]), 2))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--horizons', type=float, nargs='+', default=[0.6, 1.0, 2.0, 3.0])
    ap.add_argument('--factors', type=float, nargs='+', default=[10.0, 14.0, 20.0])
    ap.add_argument('--noisy', type=int, default=100)
    ap.add_argument('--first-seed', type=int, default=0)
    args = ap.parse_args()
    near, far = make_state((-2.0, -2.0, 1.0)), make_state((-20.0, -20.0, 15.0))
    knocked = random_starts(40)
    rows = []
    with ProcessPoolExecutor(2) as pool:
        for h in args.horizons:
            for f in args.factors:
                fixed = [(h, f, 8.0, sim, 0, near) for sim in ('paper', 'pendulum')]
                fixed += [(h, f, 15.0, sim, 0, far) for sim in ('paper', 'pendulum')]
                noisy = [(h, f, 15.0, 'noisy', seed, far)
                         for seed in range(args.first_seed, args.first_seed + args.noisy)]
                kn = [(h, f, b, 'paper', 0, s) for b in BUDGETS for s in knocked]
                out = list(pool.map(fly, fixed + noisy + kn, chunksize=4))
                arrived = [r for r in out[4:4 + args.noisy] if r[0]]
                rows.append({
                    'governor_horizon_s': h, 'braking_factor_m': f,
                    '(-2,-2,1) 8 deg paper / pendulum': [r[1:] for r in out[:2]],
                    '(-20,-20,15) 15 deg paper / pendulum': [r[1:] for r in out[2:4]],
                    'noisy far arrived': f'{len(arrived)}/{args.noisy}',
                    'noisy seeds': [args.first_seed, args.first_seed + args.noisy - 1],
                    'noisy far mean arrival s': round(float(np.mean([r[1] for r in arrived])),
                                                      2) if arrived else None,
                    'knocked arrived per budget': [
                        sum(r[0] for r in out[4 + args.noisy + 40 * i:4 + args.noisy
                                              + 40 * (i + 1)]) for i in range(len(BUDGETS))]})
                print(json.dumps(rows[-1]), flush=True)


if __name__ == '__main__':
    main()
