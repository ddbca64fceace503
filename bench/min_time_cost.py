"""What a plan with the minimum-time approach (``params/planner_min_time.yaml``: the coupled
preset with ``min_time_s: 12``) costs over many starts: seven named ones ((4.6,4.9,4.8) off
the diagonal, (-2,-2,1), (-20,-20,15) and four others) and 13 drawn in [-5,5]^3 (seed 1),
on both planning models under 6, 10 and 15 deg. Each plan is timed ``--repeats`` times,
its cone programs solved anew each time; per planning model and budget the median and the
largest of the plans' medians [ms], and how many are beyond the planning target's 50 ms;
then the slowest plans.

    python bench/min_time_cost.py [--repeats 3]
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning import settle_run
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout

PARAMS = Path(__file__).resolve().parents[1] / 'params'
NAMED = [(4.6, 4.9, 4.8), (-2.0, -2.0, 1.0), (-20.0, -20.0, 15.0), (3.0, -1.0, 2.0),
         (-4.0, 2.5, -1.0), (1.0, 1.3, 0.0), (-6.0, -3.0, 2.0)]
BUDGETS_DEG = (6.0, 10.0, 15.0)
TARGET_MS = 50.0


def starts() -> list[tuple[float, ...]]:
    rng = np.random.default_rng(1)
    return NAMED + [tuple(float(x) for x in rng.uniform(-5.0, 5.0, 3)) for _ in range(13)]


def plan_ms(planner: GreedyPlanner, start, repeats: int) -> tuple[float, int]:
    """Median plan time [ms] from ``start`` and the plan's steps."""
    state = make_state(start)[None]
    times = []
    for _ in range(repeats):
        settle_run.forget_planned()  # every plan solves its cone programs anew
        t0 = time.perf_counter()
        result = rollout(planner, planner.model, state)
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times), int(result.steps[0])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args()
    value = load_psi_file(PARAMS / 'psi_coupled.yaml')
    summary, plans = {}, []
    for model in ('paper', 'pendulum'):
        for budget in BUDGETS_DEG:
            planner = GreedyPlanner(value, model=make_planning_model(model), max_swing_deg=budget,
                                    settle_s=1.2, min_time_s=12.0)
            planner.warm_up()
            medians = []
            for start in starts():
                ms, steps = plan_ms(planner, start, args.repeats)
                medians.append(ms)
                plans.append({'planning_model': model, 'budget_deg': budget,
                              'start': [round(x, 2) for x in start], 'plan_ms': round(ms, 1),
                              'steps': steps})
            summary[f'{model}, {budget:g} deg'] = {
                'median_ms': round(statistics.median(medians), 1),
                'max_ms': round(max(medians), 1),
                f'beyond_{TARGET_MS:g}_ms': sum(m > TARGET_MS for m in medians),
                'plans': len(medians)}
    slowest = sorted(plans, key=lambda p: -p['plan_ms'])[:8]
    print(json.dumps({'summary': summary, 'slowest': slowest}, indent=1))


if __name__ == '__main__':
    main()
