"""What a plan with the minimum-time approach (``params/planner_min_time.yaml``: the coupled
preset with ``min_time_s: 12``) costs over many starts: seven named ones ((4.6,4.9,4.8) off
the diagonal, (-2,-2,1), (-20,-20,15) and four others) and 13 drawn in [-5,5]^3 (seed 1),
on both planning models under 6, 10 and 15 deg. Each plan is timed ``--repeats`` times, its
cone programs solved anew each time, after the planner's warm-up as a node's (every
length's program laid out, ``bench/min_time_layout.py``); per planning model and budget the
median and the largest of the plans' medians [ms], and how many are beyond the planning
target's 50 ms; then the slowest plans.

``--two-programs``: each plan is also timed, interleaved with it, as it was planned before
one program stood for both horizontal axes of a start along one line (two programs but for
a mirror image): the ratio per plan, and whether both give the same reference.

    python bench/min_time_cost.py [--repeats 3] [--two-programs]
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning import min_time, min_time_search, settle_run
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.min_time_axis import lead_and_follower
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


def two_programs(first, second):
    """:func:`lead_and_follower` as it was: one program for both only for a mirror image."""
    lead, follower, r = lead_and_follower(first, second)
    return (lead, follower, r) if r is not None and abs(r) == 1.0 else (first, second, None)


def planning_with(pairing) -> None:
    min_time.lead_and_follower = min_time_search.lead_and_follower = pairing


def plan_ms(planner: GreedyPlanner, start, repeats: int, pairings=(lead_and_follower,)
            ) -> tuple[list[float], list]:
    """Median plan time [ms] from ``start`` with each of ``pairings`` (timed in turn, each
    repeat), and each one's plan."""
    state = make_state(start)[None]
    times: list[list[float]] = [[] for _ in pairings]
    results = [None] * len(pairings)
    for _ in range(repeats):
        for i, pairing in enumerate(pairings):
            planning_with(pairing)
            settle_run.forget_planned()  # every plan solves its cone programs anew
            t0 = time.perf_counter()
            results[i] = rollout(planner, planner.model, state)
            times[i].append(1e3 * (time.perf_counter() - t0))
    planning_with(lead_and_follower)
    return [statistics.median(t) for t in times], results


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--two-programs', action='store_true')
    args = ap.parse_args()
    pairings = (lead_and_follower, two_programs) if args.two_programs else (lead_and_follower,)
    value = load_psi_file(PARAMS / 'psi_coupled.yaml')
    summary, plans, ratios, moved = {}, [], [], 0.0
    for model in ('paper', 'pendulum'):
        for budget in BUDGETS_DEG:
            planner = GreedyPlanner(value, model=make_planning_model(model), max_swing_deg=budget,
                                    settle_s=1.2, min_time_s=12.0)
            planner.warm_up()
            medians, medians_before = [], []
            for start in starts():
                (ms, *before), results = plan_ms(planner, start, args.repeats, pairings)
                steps = int(results[0].steps[0])
                medians.append(ms)
                plans.append({'planning_model': model, 'budget_deg': budget,
                              'start': [round(x, 2) for x in start], 'plan_ms': round(ms, 1),
                              'steps': steps})
                if before:
                    if int(results[1].steps[0]) != steps:
                        moved = np.inf
                    else:
                        moved = max(moved, float(np.max(np.abs(
                            results[0].states - results[1].states))))
                    ratios.append(ms / before[0])
                    medians_before.append(before[0])
                    plans[-1]['two_programs_ms'] = round(before[0], 1)
            summary[f'{model}, {budget:g} deg'] = {
                'median_ms': round(statistics.median(medians), 1),
                'max_ms': round(max(medians), 1),
                f'beyond_{TARGET_MS:g}_ms': sum(m > TARGET_MS for m in medians),
                'plans': len(medians)}
            if medians_before:
                summary[f'{model}, {budget:g} deg'].update({
                    'two_programs_median_ms': round(statistics.median(medians_before), 1),
                    'two_programs_max_ms': round(max(medians_before), 1),
                    f'two_programs_beyond_{TARGET_MS:g}_ms':
                        sum(m > TARGET_MS for m in medians_before)})
    slowest = sorted(plans, key=lambda p: -p['plan_ms'])[:8]
    report: dict = {'summary': summary, 'slowest': slowest}
    if ratios:
        report['against_two_programs'] = {
            'ratio_p10_p50_p90': [round(float(np.percentile(ratios, q)), 2)
                                  for q in (10, 50, 90)],
            'ratio_of_sums': round(sum(p['plan_ms'] for p in plans)
                                   / sum(p['two_programs_ms'] for p in plans), 2),
            'largest_state_difference': moved}  # inf: a plan of another length
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
