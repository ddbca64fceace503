"""The terminal settle's action share, swept side by side: the coupled preset (1.2 s settle)
with its shortest settle planned for each share of the action limits, on its own model and
on the pendulum model, from (-2,-2,1) and from eight more starts (level, climbing,
descending, near and far).

    python bench/settle_sweep.py [--shares 1 0.9 0.8 0.7] [--budgets 4 8 10 15]

For each share, planning model, simulator and budget: the arrival [s] and residual swing
[deg] (the free swing left when the vehicle then holds at the goal for 3 s) from (-2,-2,1),
and over all nine starts the mean arrival of those that arrive and the largest residual.
"""

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.models import make_model
from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state, swing_deg
from swingfree_core.evaluation.experiments import hold
from swingfree_core.planning import settle
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout

COUPLED = load_psi_file(Path(__file__).resolve().parents[1] / 'params' / 'psi_coupled.yaml')
#: (planning model, simulator): the preset on its own model, on the pendulum model, and the
#: pendulum planning model on the pendulum model.
MODELS = (('paper', 'paper'), ('paper', 'pendulum'), ('pendulum', 'pendulum'))


def starts() -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(0)
    return ([(-2.0, -2.0, 1.0), (1.5, 0.3, -0.8), (3.0, 2.5, 1.5)]
            + [tuple(s) for s in rng.uniform(4.0, 5.0, (2, 3))]
            + [tuple(s) for s in rng.uniform(-1.0, 1.0, (3, 3))] + [(-20.0, -20.0, 15.0)])


def fly(job) -> tuple[bool, float, float]:
    share, planning_model, simulator, budget, start = job
    settle.ACTION_SHARE = share  # read by each settle's search, in this worker process
    planner = GreedyPlanner(COUPLED, model=make_planning_model(planning_model),
                            max_swing_deg=budget, settle_s=1.2)
    plant = make_model(simulator)
    result = rollout(planner, plant, make_state(start)[None])
    states, _ = result.trajectory(0)
    residual = float(np.max(swing_deg(hold(plant, states[-1]))))
    return bool(result.reached[0]), float(result.arrival_time[0]), residual


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--shares', type=float, nargs='+', default=[1.0, 0.9, 0.8, 0.7])
    ap.add_argument('--budgets', type=float, nargs='+', default=[4.0, 8.0, 10.0, 15.0])
    args = ap.parse_args()
    points = starts()
    with ProcessPoolExecutor(2) as pool:
        for share in args.shares:
            for planning_model, simulator in MODELS:
                for budget in args.budgets:
                    jobs = [(share, planning_model, simulator, budget, s) for s in points]
                    out = list(pool.map(fly, jobs))
                    arrived = [r for r in out if r[0]]
                    print(json.dumps({
                        'action_share': share, 'planning_model': planning_model,
                        'simulator': simulator, 'budget_deg': budget,
                        '(-2,-2,1) arrival s': round(out[0][1], 2) if out[0][0] else None,
                        '(-2,-2,1) residual deg': round(out[0][2], 3),
                        'arrived': f'{len(arrived)}/{len(out)}',
                        'mean arrival s': round(float(np.mean([r[1] for r in arrived])), 2),
                        'largest residual deg (arrived)': round(max(r[2] for r in arrived), 3),
                    }), flush=True)


if __name__ == '__main__':
    main()
