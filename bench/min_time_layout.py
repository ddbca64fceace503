"""What laying out the minimum-time approach's cone programs costs, and what laying them out
before the first plan saves (``min_time_layout.layout``): the time to lay out one program
(median over every length of a 12 s reach, z's two states and a horizontal axis' four), all
of them as a node's warm-up does, and ``bench/min_time_cost.py``'s plans (coupled preset,
paper planning model) timed with no length laid out before each against every length laid
out: what a node's plan at new lengths paid before its warm-up laid them out.

    python bench/min_time_layout.py [--repeats 3]
"""

import argparse
import json
import statistics
import time

import numpy as np
from min_time_cost import PARAMS, starts  # this file's neighbour

from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning import min_time_axis, settle_run
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.min_time_layout import KNOT_STEPS, layout
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout

REACH_STEPS = 600  # 12 s at 50 Hz


def one_layout_us() -> float:
    times = []
    for steps in range(1, REACH_STEPS + 1):
        for n in (2, 4):
            t0 = time.perf_counter()
            layout.__wrapped__(steps, n, KNOT_STEPS)
            times.append(1e6 * (time.perf_counter() - t0))
    return statistics.median(times)


def plan_ms(planner: GreedyPlanner, start, laid_out: bool) -> float:
    """One plan [ms] from ``start``, its cone programs solved anew, with every length laid
    out (as after a node's warm-up) or none."""
    if not laid_out:
        layout.cache_clear()
    settle_run.forget_planned()
    t0 = time.perf_counter()
    rollout(planner, planner.model, make_state(start)[None])
    return 1e3 * (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args()
    report = {'one_layout_us': round(one_layout_us())}
    min_time_axis.warm_up()  # the compiled block maps, apart from the layouts
    layout.cache_clear()
    t0 = time.perf_counter()
    min_time_axis.warm_up(REACH_STEPS)
    report['warm_up_layouts_s'] = round(time.perf_counter() - t0, 2)
    value = load_psi_file(PARAMS / 'psi_coupled.yaml')
    for budget in (6.0, 10.0):
        planner = GreedyPlanner(value, model=make_planning_model('paper'), max_swing_deg=budget,
                                settle_s=1.2, min_time_s=12.0)
        planner.warm_up()
        cold, warm = [], []
        for start in starts():
            min_time_axis.warm_up(REACH_STEPS)
            warm.append(statistics.median(plan_ms(planner, start, True)
                                          for _ in range(args.repeats)))
            cold.append(statistics.median(plan_ms(planner, start, False)
                                          for _ in range(args.repeats)))
        report[f'{budget:g} deg'] = {
            'no_length_laid_out_median_ms': round(statistics.median(cold), 1),
            'every_length_laid_out_median_ms': round(statistics.median(warm), 1),
            'saved_ms_p10_p50_p90': [round(float(x), 1) for x in
                                     np.percentile(np.subtract(cold, warm), [10, 50, 90])]}
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
