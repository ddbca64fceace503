"""The minimum-time approach's cone programs with piecewise linear actions on 10-step knots
(the shipped ``KNOT_STEPS``) against free actions at every step, side by side in one run:
the cost of one reference (``min_time_reference``: the search, the programs, the check flown
on the planning model) and what it gives (steps, the swing flown on the planning model), on
both planning models, from near and far starts at rest and moving, under 6, 10 and 15 deg.
Medians over repeats [ms], alternating the two kinds so both see the same machine.

    python bench/min_time_knots.py [--repeats 5]
"""

import argparse
import json
import math
import statistics
import time

from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning.min_time import Linearization, flown_peak, min_time_reference
from swingfree_core.planning.min_time_layout import KNOT_STEPS
from swingfree_core.planning.settle import ACTION_SHARE, TerminalSettle

STARTS = {'(-2,-2,1)': make_state((-2, -2, 1)),
          '(1.5,0.3,-0.8)': make_state((1.5, 0.3, -0.8)),
          '(3,2.5,1.5) at (0.5,-0.4,0) m/s': make_state((3, 2.5, 1.5), velocity=(0.5, -0.4, 0)),
          '(-20,-20,15)': make_state((-20, -20, 15))}
BUDGETS = (6.0, 10.0, 15.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args()
    rows = []
    for name in ('paper', 'pendulum'):
        model = make_planning_model(name)
        gains = TerminalSettle(1.2, min_time_s=12.0).min_time_response(model).gains
        lin = Linearization.of(model)
        for start, state in STARTS.items():
            for budget in BUDGETS:
                times: dict[int, list[float]] = {KNOT_STEPS: [], 1: []}
                refs = {}
                for _ in range(args.repeats):
                    for knots in times:
                        t0 = time.perf_counter()
                        refs[knots] = min_time_reference(
                            state, math.radians(budget), model, lin, gains,
                            ACTION_SHARE * 3.0, knot_steps=knots)
                        times[knots].append(1e3 * (time.perf_counter() - t0))
                row = {'model': name, 'start': start, 'budget_deg': budget}
                for knots, ref in refs.items():
                    key = 'knots' if knots > 1 else 'free'
                    row[f'{key}_ms'] = statistics.median(times[knots])
                    row[f'{key}_steps'] = None if ref is None else ref.steps
                    row[f'{key}_flown_deg'] = None if ref is None else math.degrees(
                        flown_peak(ref, model, gains, state))
                row['ratio'] = row['knots_ms'] / row['free_ms']
                rows.append(row)
                print(json.dumps(row), flush=True)
    ratios = [r['ratio'] for r in rows]
    print(json.dumps({'knot_steps': KNOT_STEPS, 'median_ratio': statistics.median(ratios),
                      'ratio_range': [min(ratios), max(ratios)],
                      'extra_steps': [r['knots_steps'] - r['free_steps'] for r in rows
                                      if r['knots_steps'] and r['free_steps']]}))


if __name__ == '__main__':
    main()
