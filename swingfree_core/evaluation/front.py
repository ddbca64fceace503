"""The time-against-swing front: for each Table II start set and simulator, arrival time and
maximum swing of every method.

* the paper preset: the greedy policy of the paper's psi (``params/psi_3d.yaml``, its mean);
* the coupled planner (``params/psi_coupled.yaml``) at several swing budgets, with the
  preset's terminal settle (and, without a budget, whose governor chooses the aim, a goal
  horizon); on the simulators with the pendulum's physics, also with the pendulum planning
  model (``planning_model: pendulum``); and both again with the minimum-time approach
  (``min_time_s``, :mod:`..planning.min_time`);
* DP, ZV, ZVD, cubic and minimum jerk at several durations.

A greedy plan's arrival time is when the arrival rule first holds; a fixed-duration baseline
arrives at its duration if the rule holds at its last step. Swing is the largest ``|eta|``
up to arrival; the residual is the largest in the hold that follows
(:func:`..experiments.hold`). Random start sets and the noisy simulator average over trials;
the rows keep only the trials that arrived for the means.
"""

from __future__ import annotations

import functools
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..defaults import MAX_DURATION_S, TAU_S
from ..dynamics.models import PaperModel
from ..dynamics.planning_models import make_planning_model
from ..dynamics.state import LoadParams, swing_deg
from ..errors import ConfigError
from ..planning.arrival import ArrivalRule
from ..planning.coupled_value import CoupledValue
from ..planning.greedy import FINE_GRID, GreedyPlanner
from ..planning.rollout import rollout
from ..planning.value import ValueFunction
from .baselines import cubic, dp_lqr, execute, minimum_jerk, shaped, zv_shaper, zvd_shaper
from .experiments import hold, make_simulator, start_states

__all__ = ['FrontCase', 'front_case', 'BUDGETS_DEG', 'DURATIONS_S', 'BASELINES',
           'COUPLED_METHODS', 'PAIRED', 'front_verdict']

#: Budgets of the coupled planner [deg]; 0 is none.
BUDGETS_DEG = (0.0, 15.0, 12.0, 10.0, 8.0, 6.0, 4.0)
#: Baseline durations [s] per start set (each long enough to be within the action limits
#: for some of them, short enough to show the trade).
DURATIONS_S = {'(-2,-2,1)': (3.0, 3.5, 4.0, 4.5, 5.0, 6.0, 8.0),
               '[-1,1]^3': (2.5, 3.0, 3.5, 4.0, 5.0, 6.0),
               '[4,5]^3': (4.5, 5.0, 6.0, 7.0, 8.0, 10.0),
               '(-20,-20,15)': (9.0, 10.0, 11.0, 12.0, 14.0)}
BASELINES = ('DP', 'ZV', 'ZVD', 'cubic', 'minimum jerk')
#: The baselines the coupled planner is judged against (:func:`front_verdict`), each also
#: flown for the planner's own arrival times.
PAIRED = ('DP', 'ZVD')
#: The coupled planner's goal horizon [m] without a budget (with one, the budget's governor
#: chooses the aim, as in the preset ``params/planner_coupled.yaml``) and its terminal
#: settle [s], the preset's.
UNBUDGETED_GOAL_HORIZON_M = 6.0
COUPLED_SETTLE_S = 1.2
#: The longest minimum-time approach [s] of the rows that have it (``min_time_s``).
MIN_TIME_S = 12.0
#: The coupled planner's rows: planning model and minimum-time approach [s] (0: none, the
#: preset). The pendulum planning model's only on the simulators whose physics is the
#: pendulum's (PENDULUM_PHYSICS).
COUPLED_METHODS = {'coupled': ('paper', 0.0), 'coupled, pendulum model': ('pendulum', 0.0),
                   'coupled, minimum time': ('paper', MIN_TIME_S),
                   'coupled, pendulum model, minimum time': ('pendulum', MIN_TIME_S)}
PENDULUM_PHYSICS = ('pendulum', 'mujoco')


@dataclass(frozen=True)
class FrontCase:
    """One start set on one simulator, ``trials`` starts (or noise seeds)."""

    start_set: str
    simulator: str
    trials: int
    paper_psi: tuple
    coupled_psi: tuple
    seed: int = 0
    budgets: tuple = BUDGETS_DEG
    unbudgeted_goal_horizon_m: float = UNBUDGETED_GOAL_HORIZON_M
    settle_s: float = COUPLED_SETTLE_S


@functools.lru_cache(maxsize=64)
def _dp(duration: float, load: LoadParams):
    """DP's feedback for ``duration`` [s], the same from every start: its gains are computed
    once per duration, not once per trial."""
    return dp_lqr(duration, PaperModel(load))


def _baseline(name: str, start: np.ndarray, duration: float, load: LoadParams):
    if name == 'DP':
        return _dp(duration, load)
    if name == 'cubic':
        return cubic(start, duration)
    if name == 'minimum jerk':
        return minimum_jerk(start, duration)
    shaper = zv_shaper(load) if name == 'ZV' else zvd_shaper(load)
    return shaped(start, duration, shaper, name=name)


def _row(case: FrontCase, method: str, setting: float, reached, arrival, max_swing,
         residual) -> dict:
    reached = np.asarray(reached, bool)

    def mean(values):
        values = np.asarray(values, float)[reached]
        return float(np.mean(values)) if values.size else None

    return {'start_set': case.start_set, 'simulator': case.simulator, 'method': method,
            'setting': setting, 'trials': int(reached.size),
            'reached_pct': float(100.0 * reached.mean()), 'arrival_time_s': mean(arrival),
            'max_swing_deg': mean(max_swing), 'residual_swing_deg': mean(residual),
            'worst_max_swing_deg': float(np.max(np.asarray(max_swing, float)[reached]))
            if reached.any() else None}


def _greedy(case: FrontCase, method: str, value, budget: float, horizon: float,
            settle: float, starts, sim_factory, load, planning_model: str = 'paper',
            min_time: float = 0.0) -> dict:
    arrival_rule = ArrivalRule.for_load(load)
    reached, arrival, max_swing, residual = [], [], [], []
    for n, start in enumerate(starts):
        sim = sim_factory(n)
        planner = GreedyPlanner(value, FINE_GRID, make_planning_model(planning_model, load),
                                max_swing_deg=budget, goal_horizon_m=horizon, settle_s=settle,
                                min_time_s=min_time)
        result = rollout(planner, sim, start[None], MAX_DURATION_S, arrival_rule)
        states, _ = result.trajectory(0)
        reached.append(bool(result.reached[0]))
        arrival.append(float(result.arrival_time[0]))
        max_swing.append(float(result.max_swing_deg()[0]))
        residual.append(float(np.max(swing_deg(hold(sim, states[-1])))))
    return _row(case, method, budget, reached, arrival, max_swing, residual)


def _fixed_duration(case: FrontCase, name: str, duration: float, starts, sim_factory,
                    load) -> dict | None:
    arrival_rule = ArrivalRule.for_load(load)
    reached, max_swing, residual = [], [], []
    for n, start in enumerate(starts):
        try:
            controller = _baseline(name, start, duration, load)
        except ConfigError:
            return None  # beyond the action limits at this duration
        sim = sim_factory(n)
        states, _ = execute(controller, sim, start)
        reached.append(bool(arrival_rule.arrived(states[-1])))
        max_swing.append(float(np.max(swing_deg(states))))
        residual.append(float(np.max(swing_deg(hold(sim, states[-1])))))
    return _row(case, name, duration, reached, [duration] * len(starts), max_swing, residual)


def front_case(case: FrontCase) -> list[dict]:
    """Every method's rows for one case."""
    load = LoadParams()
    starts = start_states(case.start_set, case.trials,
                          np.random.default_rng([case.seed, len(case.start_set)]))

    def sim_factory(n: int):
        return make_simulator(case.simulator, load, seed=case.seed * 1000 + n)

    rows = [_greedy(case, 'paper preset', ValueFunction(case.paper_psi), 0.0, 0.0, 0.0,
                    starts, sim_factory, load)]
    coupled = CoupledValue(case.coupled_psi)
    for method, (planning_model, min_time) in COUPLED_METHODS.items():
        if planning_model != 'paper' and case.simulator not in PENDULUM_PHYSICS:
            continue
        for budget in case.budgets:
            horizon = case.unbudgeted_goal_horizon_m if budget == 0.0 else 0.0
            rows.append(_greedy(case, method, coupled, budget, horizon, case.settle_s, starts,
                                sim_factory, load, planning_model, min_time))
    for name in BASELINES:
        for duration in DURATIONS_S[case.start_set]:
            row = _fixed_duration(case, name, duration, starts, sim_factory, load)
            if row is not None:
                rows.append(row)
    rows += _paired(case, rows, starts, sim_factory, load)
    return rows


def _paired(case: FrontCase, rows: list[dict], starts, sim_factory, load) -> list[dict]:
    """The baselines of the verdict (PAIRED) flown for each coupled point's own arrival time
    (rounded to a step), from the same starts: rows marked ``paired``. Where one is beyond
    the action limits at that duration, a row that no trial reached."""
    times = sorted({_step_time(r['arrival_time_s']) for r in rows
                    if r['method'] in COUPLED_METHODS and r['arrival_time_s'] is not None})
    out = []
    for name in PAIRED:
        for t in times:
            row = _fixed_duration(case, name, t, starts, sim_factory, load)
            if row is None:
                n = len(starts)
                row = _row(case, name, t, [False] * n, [t] * n, [math.nan] * n, [math.nan] * n)
            out.append(dict(row, paired=True))
    return out


def _step_time(t: float) -> float:
    """``t`` [s] rounded to the planning step."""
    return round(round(t / TAU_S) * TAU_S, 6)


def run_front(cases: list[FrontCase], workers: int = 2, progress=None) -> list[dict]:
    """All cases, in ``workers`` processes; rows in the order of ``cases``."""
    rows: list[dict] = []
    if workers <= 1:
        for case in cases:
            rows += front_case(case)
            if progress:
                progress(1)
        return rows
    import multiprocessing as mp
    with ProcessPoolExecutor(workers, mp_context=mp.get_context('spawn')) as pool:
        for result in pool.map(front_case, cases):
            rows += result
            if progress:
                progress(1)
    return rows


def front_verdict(rows: list[dict], against=PAIRED) -> list[dict]:
    """For each coupled point: the swing of each baseline at the same arrival time, and
    whether the coupled planner swings no more. The baseline's swing is that of its flight
    for that very duration (a ``paired`` row, :func:`front_case`) where it arrived in every
    trial, or None where it did not; rows without paired ones are interpolated between the
    baseline's durations at which every trial arrived."""
    out = []
    for row in rows:
        if row['method'] not in COUPLED_METHODS or row['arrival_time_s'] is None:
            continue
        same = [r for r in rows if r['start_set'] == row['start_set']
                and r['simulator'] == row['simulator']]
        verdict = dict(row)
        t = row['arrival_time_s']
        step_time = _step_time(t)
        for name in against:
            paired = [r for r in same if r['method'] == name and r.get('paired')
                      and r['setting'] == step_time]
            if paired:
                verdict[name] = paired[0]['max_swing_deg'] \
                    if paired[0]['reached_pct'] == 100.0 else None
                continue
            pts = sorted((r['arrival_time_s'], r['max_swing_deg']) for r in same
                         if r['method'] == name and r['reached_pct'] == 100.0)
            if len(pts) < 1 or not pts[0][0] <= t <= pts[-1][0]:
                verdict[name] = None
                continue
            times, swings = zip(*pts)
            verdict[name] = float(np.interp(t, times, swings))
        compared = [verdict[n] for n in against if verdict[n] is not None]
        # None: no baseline arrived in every trial at this time, so there is nothing to beat.
        verdict['no_more_swing'] = None if not compared else all(
            row['max_swing_deg'] <= swing + 1e-9 for swing in compared)
        out.append(verdict)
    return out

