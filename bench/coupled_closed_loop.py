"""The coupled preset flown in closed loop (the node's law, without ROS) on the tracking
vehicle and on the MuJoCo quadrotor, also with the pendulum planning model and with the
minimum-time approach (``min_time_s: 6``, the plan's reference flown), nominal and with a
40 deg/s knock at 3 s, from (-2,-2,1) (or each ``--start``) to (0,0,1), against the paper
preset: arrival, max swing, residual swing.

    python bench/coupled_closed_loop.py [--start X Y Z [X Y Z ...]]
"""

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.evaluation.disturbances import CASES
from swingfree_core.evaluation.flight_sim import Disturbances, fly_waypoints
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file

PARAMS = Path(__file__).resolve().parents[1] / 'params'


def planners() -> dict:
    coupled = load_psi_file(PARAMS / 'psi_coupled.yaml')
    return {'paper preset': GreedyPlanner(load_psi_file(PARAMS / 'psi_3d.yaml')),
            'coupled preset': GreedyPlanner(coupled, max_swing_deg=10.0, settle_s=1.2),
            'coupled, no settle': GreedyPlanner(coupled, max_swing_deg=10.0),
            'coupled preset, pendulum planning model': GreedyPlanner(
                coupled, model=make_planning_model('pendulum'), max_swing_deg=10.0,
                settle_s=1.2),
            'coupled preset, minimum time': GreedyPlanner(
                coupled, max_swing_deg=10.0, settle_s=1.2, min_time_s=6.0),
            'coupled preset, pendulum planning model, minimum time': GreedyPlanner(
                coupled, model=make_planning_model('pendulum'), max_swing_deg=10.0,
                settle_s=1.2, min_time_s=6.0)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--start', type=float, nargs='+', default=[-2.0, -2.0, 1.0], metavar='M',
                    help='start positions [m], three numbers each')
    args = ap.parse_args()
    if len(args.start) % 3:
        ap.error('--start takes three numbers per start')
    starts = [tuple(args.start[i:i + 3]) for i in range(0, len(args.start), 3)]
    rows = []
    for start in starts:
        for plant in ('point', 'mujoco'):
            for case in ('nominal', 'knock 40 deg/s at 3 s'):
                dist = dataclasses.replace(Disturbances() if case == 'nominal' else CASES[case],
                                           plant=plant)
                for name, planner in planners().items():
                    r = fly_waypoints(planner, start, [np.array([0.0, 0.0, 1.0])],
                                      'closed_loop', dist)[0]
                    rows.append({'start': list(start), 'plant': plant, 'case': case,
                                 'planner': name,
                                 'arrival_s': r.arrival_time_s and round(r.arrival_time_s, 2),
                                 'max_swing_deg': round(r.max_swing_deg, 2),
                                 'residual_swing_deg': round(r.residual_swing_deg, 2)})
    print(json.dumps(rows, indent=1))


if __name__ == '__main__':
    main()
