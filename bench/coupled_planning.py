"""Planning cost of the coupled planner and its swing budget, side by side with the paper
preset in the same run.

* one 750-step-capped plan from (-2,-2,1) on the planner's own planning model (``rollout``,
  as a node plans), for the paper preset, the coupled value without a budget, and with
  budgets of 10 and 6 deg (the coupled ones with the preset's 1.2 s settle), under 10 deg
  with the pendulum planning model, and under 10 and 6 deg with the 12 s minimum-time
  approach (its plan includes the cone programs; ``action_us`` is the greedy law's along that
  plan, as a tick after a knock would choose it, ``reference_tick_us`` a tick that tracks
  the reference: the knock check and the tracking action);
* one closed-loop action (``GreedyPlanner.action_index_one``) from states along those plans,
  the per-tick cost of the policy, and of it the budget's governor alone;
* one plan from (-20,-20,15) with the 15 deg budget and the settle, and one that takes all
  750 steps (15 s): from there under a 4 deg budget, which does not arrive in time; and from
  there under 15 and 10 deg with the 12 s minimum-time approach; and minimum-time plans
  from (4.6,4.9,4.8), off the diagonal, where x and y are two programs, under 10 and 6 deg.

Medians over repeats [ms, or us per action]; ratios to the paper preset.

    python bench/coupled_planning.py [--repeats 15]
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.planning import settle_run
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout

PARAMS = Path(__file__).resolve().parents[1] / 'params'
#: A start [m] off the diagonal: x's and y's programs differ, and both are solved.
OFF_DIAGONAL = (4.6, 4.9, 4.8)
CASES = {'paper preset': ('psi_3d.yaml', 0.0, 0.0, 0.0, 'paper', 0.0),
         'coupled, no budget': ('psi_coupled.yaml', 0.0, 6.0, 1.2, 'paper', 0.0),
         'coupled, 10 deg': ('psi_coupled.yaml', 10.0, 0.0, 1.2, 'paper', 0.0),
         'coupled, 6 deg': ('psi_coupled.yaml', 6.0, 0.0, 1.2, 'paper', 0.0),
         'coupled, 10 deg, pendulum planning model': ('psi_coupled.yaml', 10.0, 0.0, 1.2,
                                                      'pendulum', 0.0),
         'coupled, 10 deg, minimum-time approach': ('psi_coupled.yaml', 10.0, 0.0, 1.2,
                                                    'paper', 12.0),
         'coupled, 6 deg, minimum-time approach': ('psi_coupled.yaml', 6.0, 0.0, 1.2,
                                                   'paper', 12.0)}


def planner(name: str) -> GreedyPlanner:
    file, budget, horizon, settle, planning_model, min_time = CASES[name]
    return GreedyPlanner(load_psi_file(PARAMS / file), model=make_planning_model(planning_model),
                         max_swing_deg=budget, goal_horizon_m=horizon, settle_s=settle,
                         min_time_s=min_time)


def plan_ms(p: GreedyPlanner, start) -> tuple[float, np.ndarray, object]:
    state = np.zeros((1, 10))
    state[0, :3] = start
    settle_run.forget_planned()  # every plan solves its cone programs anew
    t0 = time.perf_counter()
    result = rollout(p, p.model, state)
    reference = result.references[0] if result.references else None
    return 1e3 * (time.perf_counter() - t0), result.trajectory(0)[0], reference


def reference_tick_us(p: GreedyPlanner, states: np.ndarray, reference) -> float:
    """A closed-loop tick along a minimum-time plan: the settle run's step (its knock check)
    and the tracking action, per state [us]."""
    run = p.settle_run(reference, solve=False)
    t0 = time.perf_counter()
    for k, s in enumerate(states[:-1]):
        j = run.step(s, k)
        if j is not None:
            run.action(j, s)
    return 1e6 * (time.perf_counter() - t0) / (len(states) - 1)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeats', type=int, default=15)
    args = ap.parse_args()
    out: dict = {}
    for _ in range(args.repeats):  # interleaved, so load changes hit every case alike
        for name in CASES:
            ms, states, reference = plan_ms(planner(name), (-2.0, -2.0, 1.0))
            p = planner(name)
            t0 = time.perf_counter()
            for s in states:
                p.action_index_one(s)
            tick_us = 1e6 * (time.perf_counter() - t0) / len(states)
            row = out.setdefault(name, {'plan_ms': [], 'action_us': [], 'steps': len(states) - 1,
                                        'governor_us': []})
            row['plan_ms'].append(ms)
            row['action_us'].append(tick_us)
            if reference is not None:
                row.setdefault('reference_tick_us', []).append(
                    reference_tick_us(p, states, reference))
            if p.aim.governor is not None:  # the budget's aim alone, along the same plan
                t0 = time.perf_counter()
                for s in states:
                    p.aim.governor.fraction_one(s)
                row['governor_us'].append(1e6 * (time.perf_counter() - t0) / len(states))
    coupled = load_psi_file(PARAMS / 'psi_coupled.yaml')
    far, full, far_min_time, off_diagonal = [], [], {15.0: [], 10.0: []}, {10.0: [], 6.0: []}
    for _ in range(max(3, args.repeats // 3)):
        far.append(plan_ms(GreedyPlanner(coupled, max_swing_deg=15.0, settle_s=1.2),
                           (-20.0, -20.0, 15.0))[0])
        ms, states, _ = plan_ms(GreedyPlanner(coupled, max_swing_deg=4.0, settle_s=1.2),
                             (-20.0, -20.0, 15.0))
        full.append((ms, len(states) - 1))
        for budget, times in far_min_time.items():
            times.append(plan_ms(GreedyPlanner(coupled, max_swing_deg=budget, settle_s=1.2,
                                               min_time_s=12.0), (-20.0, -20.0, 15.0))[0])
        for budget, times in off_diagonal.items():
            times.append(plan_ms(GreedyPlanner(coupled, max_swing_deg=budget, settle_s=1.2,
                                               min_time_s=12.0), OFF_DIAGONAL)[0])
    base = statistics.median(out['paper preset']['plan_ms'])
    summary = {name: {'steps': r['steps'], 'plan_ms': round(statistics.median(r['plan_ms']), 2),
                      'plan_ratio': round(statistics.median(r['plan_ms']) / base, 2),
                      'action_us': round(statistics.median(r['action_us']), 1),
                      'action_p_max_us': round(max(r['action_us']), 1),
                      **({'governor_us': round(statistics.median(r['governor_us']), 1)}
                         if r['governor_us'] else {}),
                      **({'reference_tick_us': round(statistics.median(r['reference_tick_us']), 1)}
                         if r.get('reference_tick_us') else {})}
               for name, r in out.items()}
    summary['coupled, 15 deg, from (-20,-20,15)'] = {'plan_ms': round(statistics.median(far), 1)}
    summary['coupled, 4 deg, from (-20,-20,15)'] = {
        'steps': full[0][1], 'plan_ms': round(statistics.median(m for m, _ in full), 1),
        'us_per_step': round(1e3 * statistics.median(m / n for m, n in full), 1)}
    for budget, times in far_min_time.items():
        summary[f'coupled, {budget:g} deg, minimum-time approach, from (-20,-20,15)'] = {
            'plan_ms': round(statistics.median(times), 1)}
    for budget, times in off_diagonal.items():
        summary[f'coupled, {budget:g} deg, minimum-time approach, from {OFF_DIAGONAL}'] = {
            'plan_ms': round(statistics.median(times), 1)}
    print(json.dumps(summary, indent=1))


if __name__ == '__main__':
    main()
