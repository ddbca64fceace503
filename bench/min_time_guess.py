"""The minimum-time search's first try: how close it is to the least feasible number of steps,
how many cone-program tries a search takes from it, and the least-squares fit behind
``GUESS_TIME_FACTOR`` and ``GUESS_HALF_PERIODS`` (``swingfree_core/planning/min_time_search.py``).

Random starts (seeded): positions uniform in a cube of half-width 1, 3, 8 or 20 m about the
goal, four in ten moving at up to 1 m/s per axis; both planning models; budgets 4, 6, 8, 10
and 15 deg. Each start's first search (the budget share ``FIRST_MARGIN``) runs twice side
by side, from the shipped guess and from the old one (1.15 times the slower horizontal
axis' rest-to-rest time plus its stopping time, ``ceil(1.15 t / tau) + 1``), counting the
tries and timing them (the reference's own programs after the search too). Each try
solves the least-amplitude programs at the knots (``min_time_search.RelaxationExcess``).

    python bench/min_time_guess.py [--per-case 10] [--seed 2]
"""

import argparse
import json
import math
import statistics
import time

import numpy as np

from swingfree_core.defaults import GRAVITY_M_S2
from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.planning import min_time, min_time_search
from swingfree_core.planning.settle import ACTION_SHARE, TerminalSettle

LIMIT = ACTION_SHARE * 3.0
BUDGETS = (4.0, 6.0, 8.0, 10.0, 15.0)


def old_guess(state, split, tau, omega, limit) -> int:
    t = 0.0
    for (idx, _), share in zip(min_time_search.AXES[:2], split):
        accel = GRAVITY_M_S2 * math.tan(max(share, 1e-3))
        t = max(t, 2.0 * math.sqrt(abs(state[idx[0]]) / accel) + abs(state[idx[1]]) / accel)
    return int(math.ceil(1.15 * t / tau)) + 1


def horizontal_time(state, split) -> float:
    """The fit's feature: the slower horizontal axis' bang-bang time [s]."""
    return max(min_time_search.stopping_time(float(state[i]), float(state[i + 3]),
                                      GRAVITY_M_S2 * math.tan(share))
               for i, share in zip((0, 1), split))


def search(state, split, guess, model, lin, longest) -> tuple[int, int, float]:
    """(least steps, tries, seconds) of one first search from ``guess``."""
    tries = [0]
    call = min_time_search.RelaxationExcess.__call__

    def counted(self, steps):
        tries[0] += 1  # the search's tries; not the reference's own programs
        return call(self, steps)

    load = model.load
    omega = math.sqrt(load.gravity / load.cable_length)
    saved = min_time.guess_steps
    min_time.guess_steps, min_time_search.RelaxationExcess.__call__ = guess, counted
    try:
        t0 = time.perf_counter()
        found = min_time._plan(lin, state, split, longest, LIMIT, omega, model.tau)
        seconds = time.perf_counter() - t0
    finally:
        min_time.guess_steps, min_time_search.RelaxationExcess.__call__ = saved, call
    return (-1 if found is None else found[0]), tries[0], seconds


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--per-case', type=int, default=10, help='starts per model and budget')
    ap.add_argument('--seed', type=int, default=2)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    rows = []
    for name in ('paper', 'pendulum'):
        model = make_planning_model(name)
        lin = min_time.Linearization.of(model)
        longest = len(TerminalSettle(1.2, min_time_s=12.0).min_time_response(model).gains)
        omega = math.sqrt(model.load.gravity / model.load.cable_length)
        for budget in BUDGETS:
            for _ in range(args.per_case):
                state = np.zeros(10)
                scale = rng.choice([1.0, 3.0, 8.0, 20.0])
                state[:3] = rng.uniform(-scale, scale, 3)
                if rng.random() < 0.4:
                    state[3:6] = rng.uniform(-1.0, 1.0, 3)
                split = min_time.axis_split(state, min_time.FIRST_MARGIN
                                            * math.radians(budget), omega)
                new = search(state, split, min_time.guess_steps, model, lin, longest)
                old = search(state, split, old_guess, model, lin, longest)
                if new[0] < 0:
                    continue
                rows.append({'least': new[0], 'old_least': old[0],
                             'guess': min_time.guess_steps(state, split, model.tau, omega,
                                                            LIMIT),
                             'old_guess': old_guess(state, split, model.tau, omega, LIMIT),
                             'tries': new[1], 'old_tries': old[1], 'ms': 1e3 * new[2],
                             'old_ms': 1e3 * old[2],
                             'feature_steps': horizontal_time(state, split) / model.tau,
                             'half_period_steps': math.pi / omega / model.tau})
    least = np.array([r['least'] for r in rows], float)
    features = np.array([[r['feature_steps'], r['half_period_steps']] for r in rows])
    fit = np.linalg.lstsq(features, least, rcond=None)[0]

    def errors(key):
        e = np.abs(np.array([r[key] for r in rows]) - least)
        return {'median': float(np.median(e)), 'p90': float(np.percentile(e, 90)),
                'max': float(e.max())}

    print(json.dumps({
        'plans': len(rows),
        'same_least_both_ways': sum(r['least'] == r['old_least'] for r in rows),
        'fit': {'time_factor': round(float(fit[0]), 3), 'half_periods': round(float(fit[1]), 3)},
        'guess_error_steps': {'shipped': errors('guess'), 'old': errors('old_guess')},
        'tries_mean': {'shipped': statistics.mean(r['tries'] for r in rows),
                       'old': statistics.mean(r['old_tries'] for r in rows)},
        'search_ms_median': {'shipped': statistics.median(r['ms'] for r in rows),
                             'old': statistics.median(r['old_ms'] for r in rows)},
        'search_time_ratio_median': statistics.median(r['ms'] / r['old_ms'] for r in rows),
    }, indent=1))


if __name__ == '__main__':
    main()
