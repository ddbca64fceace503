"""From (-20,-20,15): the coupled planner with a 15 deg budget and its 1.2 s settle against
the paper preset, and with a 12 s minimum-time approach (``min_time_s: 12``, as in
``params/planner_min_time.yaml``), over noisy-simulator trials (each its own noise seed),
and once on the paper and pendulum models. Reached share, arrival time and max swing.
``--tail``: the coupled preset's noisy trials only: percentiles of their arrival times,
how long they take to come within the settle's 1.75 m and how long from there, against the
noise-free flight; and each trial that does not arrive in 15 s: its top speed, the farthest
it got from the goal (after starting 32 m away) and its last state. ``--sources``: the
coupled preset's trials with the noise on some state components only (position, velocity,
swing, position and velocity, all): which of them costs the arrivals. Each trial draws the
same noise as the full noisy model of its seed, and applies it to those components.

    python bench/far_start_noisy.py [--trials 100] [--case min-time] [--tail] [--sources]
"""

import argparse
import json
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.models import NoisyModel, PaperModel, make_model
from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout

PARAMS = Path(__file__).resolve().parents[1] / 'params'
START = make_state((-20.0, -20.0, 15.0))[None]
#: ``--case`` names of the cases.
CASE_NAMES = {'paper': 'paper preset', 'coupled': 'coupled, 15 deg, 1.2 s settle',
              'coupled-pendulum': 'coupled, 15 deg, 1.2 s settle, pendulum planning model',
              'min-time': 'coupled, 15 deg, 1.2 s settle, 12 s minimum time'}


def fly(value, budget, horizon, settle, planning_model, min_time, simulator, seed):
    planner = GreedyPlanner(value, model=make_planning_model(planning_model),
                            max_swing_deg=budget, goal_horizon_m=horizon, settle_s=settle,
                            min_time_s=min_time)
    result = rollout(planner, make_model(simulator, seed=seed), START)
    return bool(result.reached[0]), float(result.arrival_time[0]), \
        float(result.max_swing_deg()[0])


def tail(value, trials: int) -> dict:
    """The coupled preset's noisy trials: when they arrive, where the time goes, and each
    miss."""
    planner = GreedyPlanner(value, model=make_planning_model('paper'), max_swing_deg=15.0,
                            settle_s=1.2)
    tau, near_m = planner.model.tau, planner.settle.radius_m
    omega2 = planner.model.load.gravity / planner.model.load.cable_length

    def phases(result, distance: np.ndarray) -> tuple[float, float]:
        near = float(np.argmax(distance < near_m) * tau)
        return near, float(result.arrival_time[0]) - near

    arrived, missed = [], []
    for seed in range(trials):
        result = rollout(planner, make_model('noisy', seed=seed), START)
        states = result.states[:, 0]
        distance = np.linalg.norm(states[:, :3], axis=1)
        if result.reached[0]:
            arrived.append((float(result.arrival_time[0]), *phases(result, distance),
                            float(distance.max())))
            continue
        speed = np.linalg.norm(states[:, 3:6], axis=1)
        last = states[-1]
        missed.append({'seed': seed, 'top_speed_m_s': round(float(speed.max()), 2),
                       'farthest_m': round(float(distance.max()), 1),
                       'farthest_at_s': round(float(np.argmax(distance) * tau), 2),
                       'last_distance_m': round(float(distance[-1]), 3),
                       'last_speed_m_s': round(float(speed[-1]), 3),
                       'last_amplitude_deg': round(float(np.degrees(np.sqrt(
                           np.sum(last[6:8] ** 2) + np.sum(last[8:10] ** 2) / omega2))), 2)})
    times = np.array(arrived)
    nominal = rollout(planner, make_model('paper'), START)
    nominal_phases = phases(nominal, np.linalg.norm(nominal.states[:, 0, :3], axis=1))

    def percentiles(column: np.ndarray) -> dict:
        return {f'p{q}': round(float(np.percentile(column, q)), 2) for q in (50, 90, 99)}

    return {'trials': trials, 'arrived': len(arrived),
            'arrival_s': {**percentiles(times[:, 0]), 'max': round(float(times[:, 0].max()), 2)},
            'within_1.75_m_s': percentiles(times[:, 1]),
            'from_there_to_arrival_s': percentiles(times[:, 2]),
            'arrived_farthest_m': percentiles(times[:, 3]),
            'arrived_beyond_40_m': int(np.sum(times[:, 3] > 40.0)),
            'noise_free': dict(zip(('arrival_s', 'within_1.75_m_s', 'from_there_to_arrival_s'),
                                   (round(float(nominal.arrival_time[0]), 2),
                                    *(round(x, 2) for x in nominal_phases)))),
            'misses': missed}


#: ``--sources``: the state components each case puts the noise on.
SOURCES = {'position': slice(0, 3), 'velocity': slice(3, 6), 'swing': slice(6, 10),
           'position and velocity': slice(0, 6), 'all': slice(0, 10)}


class ComponentNoise(NoisyModel):
    """The noisy paper model with its noise on the components ``components`` only (a
    slice of the state): the same draws as the full model's, the rest set aside."""

    def __init__(self, components: slice, seed: int) -> None:
        super().__init__(PaperModel(), 0.05, seed)
        self.mask = np.zeros(10)
        self.mask[components] = 1.0

    def step(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        clean = self.model.step(states, actions)
        noise = self.rng.uniform(-self.fraction, self.fraction, clean.shape)
        return clean * (1.0 + self.mask * noise)


def sources(value, trials: int) -> dict:
    """The coupled preset's trials with the noise on each of :data:`SOURCES`: how many
    arrive, their arrival-time percentiles and median max swing."""
    planner = GreedyPlanner(value, model=make_planning_model('paper'), max_swing_deg=15.0,
                            settle_s=1.2)
    out = {}
    for name, components in SOURCES.items():
        results = [rollout(planner, ComponentNoise(components, seed), START)
                   for seed in range(trials)]
        times = np.array([r.arrival_time[0] for r in results if r.reached[0]])
        out[name] = {'reached': len(times), 'trials': trials,
                     **{f'arrival_s_p{q}': round(float(np.percentile(times, q)), 2)
                        for q in (50, 90, 99)},
                     'max_swing_deg_median': round(float(np.median(
                         [r.max_swing_deg()[0] for r in results])), 1)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--trials', type=int, default=100)
    ap.add_argument('--tail', action='store_true',
                    help="only the coupled preset's noisy trials: arrival times and misses")
    ap.add_argument('--sources', action='store_true',
                    help="only the coupled preset's trials, with the noise on some state "
                         'components at a time')
    ap.add_argument('--case', choices=sorted(CASE_NAMES), action='append',
                    help='only these cases (repeatable; default: all four)')
    args = ap.parse_args()
    coupled = load_psi_file(PARAMS / 'psi_coupled.yaml')
    if args.tail:
        print(json.dumps(tail(coupled, args.trials), indent=1))
        return
    if args.sources:
        print(json.dumps(sources(coupled, args.trials), indent=1))
        return
    cases = {'paper preset': (load_psi_file(PARAMS / 'psi_3d.yaml'), 0.0, 0.0, 0.0, 'paper', 0.0),
             'coupled, 15 deg, 1.2 s settle': (coupled, 15.0, 0.0, 1.2, 'paper', 0.0),
             'coupled, 15 deg, 1.2 s settle, pendulum planning model':
                 (coupled, 15.0, 0.0, 1.2, 'pendulum', 0.0),
             'coupled, 15 deg, 1.2 s settle, 12 s minimum time':
                 (coupled, 15.0, 0.0, 1.2, 'paper', 12.0)}
    if args.case:
        cases = {CASE_NAMES[c]: cases[CASE_NAMES[c]] for c in args.case}
    out = {}
    for name, (value, budget, horizon, settle, planning_model, min_time) in cases.items():
        runs = [fly(value, budget, horizon, settle, planning_model, min_time, 'noisy', seed)
                for seed in range(args.trials)]
        reached = [r for r in runs if r[0]]
        out[name] = {
            'noisy_trials': args.trials, 'noisy_reached_pct': 100.0 * len(reached) / len(runs),
            'noisy_arrival_s_mean': float(np.mean([r[1] for r in reached])) if reached else None,
            'noisy_max_swing_deg_mean': float(np.mean([r[2] for r in runs])),
            'noisy_max_swing_deg_worst': float(np.max([r[2] for r in runs])),
            **{f'{sim}_{key}': figure for sim in ('paper', 'pendulum') for key, figure in zip(
                ('reached', 'arrival_s', 'max_swing_deg'),
                fly(value, budget, horizon, settle, planning_model, min_time, sim, 0))}}
    print(json.dumps(out, indent=1))


if __name__ == '__main__':
    main()
