"""``swingfree plan``: one greedy trajectory from a start to a goal, summarized, and
optionally written as CSV and PNG."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .cli_args import ANGLE_DEG, POSITION, SPEED, number_arg, trial_arg
from .defaults import (
    ACTION_STEP_M_S2,
    CABLE_LENGTH_M,
    MAX_DURATION_S,
    MAX_MIN_TIME_S,
    MAX_SETTLE_S,
)
from .dynamics.models import SIMULATOR_NAMES
from .dynamics.planning_models import PLANNING_MODEL_NAMES, make_planning_model
from .dynamics.state import LoadParams, make_state
from .evaluation.trajectory_csv import write_trajectory_csv
from .planning.actions import ActionGrid
from .planning.arrival import ArrivalRule
from .planning.greedy import GreedyPlanner
from .planning.psi_file import load_psi_file
from .planning.rollout import rollout
from .planning.summary import TrajectorySummary

__all__ = ['add_plan', 'cmd_plan']


def add_plan(sub) -> None:
    p = sub.add_parser('plan', help='generate a greedy trajectory to the goal')
    p.add_argument('--psi', required=True, type=Path, help='psi file (YAML)')
    p.add_argument('--trial', type=trial_arg, default='mean', help="trial index or 'mean'")
    p.add_argument('--start', required=True, nargs=3, type=POSITION, metavar=('X', 'Y', 'Z'),
                   help='start position [m], world frame')
    p.add_argument('--goal', nargs=3, type=POSITION, default=(0.0, 0.0, 0.0),
                   metavar=('X', 'Y', 'Z'), help='goal position [m], world frame')
    p.add_argument('--velocity', nargs=3, type=SPEED, default=(0.0, 0.0, 0.0),
                   metavar=('VX', 'VY', 'VZ'), help='start velocity [m/s]')
    p.add_argument('--swing', nargs=2, type=ANGLE_DEG, default=(0.0, 0.0),
                   metavar=('PHI_DEG', 'THETA_DEG'), help='start load angles [deg]')
    p.add_argument('--simulator', choices=SIMULATOR_NAMES + ('mujoco',), default='paper',
                   help='mujoco: the physics plant, flown through the 50 Hz setpoints')
    p.add_argument('--seed', type=int, default=0, help='noise seed of the noisy simulator')
    p.add_argument('--action-step', type=number_arg(0.005, 3.0), default=ACTION_STEP_M_S2,
                   help='action grid step [m/s^2]')
    p.add_argument('--max-duration', type=number_arg(0.02, 600.0), default=MAX_DURATION_S,
                   help='[s]')
    p.add_argument('--cable-length', type=number_arg(0.05, 10.0), default=CABLE_LENGTH_M)
    p.add_argument('--max-swing-deg', type=number_arg(0.0, 80.0), default=0.0,
                   help='swing budget [deg] of every action; 0: none')
    p.add_argument('--goal-horizon', type=number_arg(0.0, 1e4), default=0.0,
                   help='aim at most this far along the way to the goal [m]; 0: at it')
    p.add_argument('--settle', type=number_arg(0.0, MAX_SETTLE_S), default=0.0,
                   help='fly the last stretch by a finite-horizon LQR this long [s]; 0: none')
    p.add_argument('--min-time', type=number_arg(0.0, MAX_MIN_TIME_S), default=0.0,
                   help='where the goal can be reached at rest within this long [s] under the '
                        'budget, fly the minimum-time trajectory (needs --settle; node '
                        'parameter min_time_s); 0: none')
    p.add_argument('--planning-model', choices=PLANNING_MODEL_NAMES, default='paper',
                   help="the model the planner predicts with: the paper's equations or the "
                        "pendulum's (node parameter planning_model)")
    p.add_argument('--brute-force', action='store_true',
                   help='enumerate every action (slow reference)')
    p.add_argument('--out', type=Path, help='write the trajectory as CSV')
    p.add_argument('--plot', type=Path, help='write a PNG of the trajectory')
    p.add_argument('--json', action='store_true', help='print the summary as JSON')


def cmd_plan(args) -> int:
    value = load_psi_file(args.psi, args.trial)
    load = LoadParams(cable_length=args.cable_length)
    from .evaluation.experiments import make_simulator
    simulator = make_simulator(args.simulator, load, seed=args.seed)
    planner = GreedyPlanner(value, ActionGrid(step=args.action_step),
                            make_planning_model(args.planning_model, load),
                            method='brute' if args.brute_force else 'exact',
                            max_swing_deg=args.max_swing_deg, goal_horizon_m=args.goal_horizon,
                            settle_s=args.settle, min_time_s=args.min_time)
    start = make_state(np.subtract(args.start, args.goal), args.velocity, np.radians(args.swing))
    result = rollout(planner, simulator, start[None], args.max_duration,
                     ArrivalRule.for_load(load))
    states, actions = result.trajectory(0)
    summary = TrajectorySummary.of_states(states, result.tau, bool(result.reached[0])).as_dict(
        'reached', 'arrival_time_s', 'final_distance_m', 'final_swing_deg', 'max_swing_deg',
        'steps')
    followed = bool(result.references and result.references[0] is not None)
    if args.min_time > 0.0:  # whether the goal was within reach of the minimum-time approach
        summary['minimum_time'] = followed
    if args.out:
        write_trajectory_csv(args.out, states, actions, result.tau, np.asarray(args.goal))
        summary['csv'] = str(args.out)
    if args.plot:
        from .evaluation.plots import plot_trajectory
        plot_trajectory(args.plot, states, actions, result.tau,
                        title=f"{'minimum-time' if followed else 'greedy'} plan from "
                              f'{tuple(args.start)} ({args.simulator})')
        summary['plot'] = str(args.plot)
    if args.json:
        print(json.dumps(summary))
    else:
        for key, val in summary.items():
            print(f'{key:>18}: {val:.3f}' if isinstance(val, float) else f'{key:>18}: {val}')
    return 0 if summary['reached'] else 1
