"""Does every budgeted plan arrive? Random starts in [-3,3]^3 with up to 15 deg of swing (a
knock before the plan), under swing budgets of 5-15 deg, for the coupled preset (1.2 s
settle) and the paper preset, both with the budget's reference governor, at several values
of the braking horizon ``BRAKING_HORIZON_M`` (at a distance d the plan aims at most
sqrt(that tan(budget) d) ahead, ``swingfree_core/planning/aim.py``); with each, the
(-20,-20,15) start on the paper model and over noisy trials. Side by side in one run.

    python bench/budget_robustness.py [--starts 40] [--noisy 40] [--factors 0 10 14 20]

A factor of 0 is no braking horizon: the governor alone.
"""

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.models import make_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning.aim import GoalAim
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout

PARAMS = Path(__file__).resolve().parents[1] / 'params'
VALUES = {'coupled': ('psi_coupled.yaml', 0.0, 1.2), 'paper preset': ('psi_3d.yaml', 0.0, 0.0)}
BUDGETS = {'coupled': (5.0, 8.0, 10.0, 15.0), 'paper preset': (5.0, 8.0)}


def planner(name: str, budget: float, factor: float) -> GreedyPlanner:
    file, horizon, settle = VALUES[name]
    p = GreedyPlanner(load_psi_file(PARAMS / file), max_swing_deg=budget,
                             goal_horizon_m=horizon, settle_s=settle)
    p.aim = GoalAim.of(horizon, budget, p.aim.governor, factor if factor > 0 else math.inf)
    return p


def random_starts(n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    out = []
    for _ in range(n):
        swing = np.radians(rng.uniform(0, 15)) * rng.normal(size=2) / np.sqrt(2)
        out.append(make_state(tuple(rng.uniform(-3, 3, 3)), swing=tuple(swing)))
    return out


def sweep(job) -> dict:
    name, budget, factor, n = job
    arrived = []
    times = []
    for start in random_starts(n):
        result = rollout(planner(name, budget, factor), make_model('paper'), start[None])
        arrived.append(bool(result.reached[0]))
        if result.reached[0]:
            times.append(float(result.arrival_time[0]))
    return {'planner': name, 'budget_deg': budget, 'factor': factor,
            'arrived': f'{sum(arrived)}/{n}', 'mean_arrival_s': round(float(np.mean(times)), 2)}


def far(job) -> dict:
    factor, noisy = job
    start = make_state((-20.0, -20.0, 15.0))[None]
    paper = rollout(planner('coupled', 15.0, factor), make_model('paper'), start)
    runs = [rollout(planner('coupled', 15.0, factor), make_model('noisy', seed=s), start)
            for s in range(noisy)]
    reached = [r for r in runs if r.reached[0]]
    return {'factor': factor, 'paper_arrival_s': round(float(paper.arrival_time[0]), 2),
            'paper_max_swing_deg': round(float(paper.max_swing_deg()[0]), 2),
            'noisy_reached': f'{len(reached)}/{noisy}',
            'noisy_mean_arrival_s': round(float(np.mean([r.arrival_time[0] for r in reached])),
                                          2)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--starts', type=int, default=40)
    ap.add_argument('--noisy', type=int, default=40)
    ap.add_argument('--factors', type=float, nargs='+', default=[0.0, 10.0, 14.0, 20.0])
    args = ap.parse_args()
    jobs = [(name, b, f, args.starts) for f in args.factors for name in VALUES
            for b in BUDGETS[name]]
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(sweep, jobs))
        fars = list(pool.map(far, [(f, args.noisy) for f in args.factors]))
    print(json.dumps({'random_starts': rows, 'far_start': fars}, indent=1))


if __name__ == '__main__':
    main()
