"""The coupled preset flown in closed loop (the node's law, without ROS) on the tracking
vehicle and on the MuJoCo quadrotor, nominal and with a 40 deg/s knock at 3 s, from
(-2,-2,1) (or ``--start``) to (0,0,1), against the paper preset: arrival, max swing, residual
swing.

    python bench/coupled_closed_loop.py [--start X Y Z]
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
                settle_s=1.2)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--start', type=float, nargs=3, default=(-2.0, -2.0, 1.0), metavar='M')
    start = tuple(ap.parse_args().start)
    rows = []
    for plant in ('point', 'mujoco'):
        for case in ('nominal', 'knock 40 deg/s at 3 s'):
            dist = dataclasses.replace(Disturbances() if case == 'nominal' else CASES[case],
                                       plant=plant)
            for name, planner in planners().items():
                r = fly_waypoints(planner, start, [np.array([0.0, 0.0, 1.0])],
                                  'closed_loop', dist)[0]
                rows.append({'plant': plant, 'case': case, 'planner': name,
                             'arrival_s': r.arrival_time_s and round(r.arrival_time_s, 2),
                             'max_swing_deg': round(r.max_swing_deg, 2),
                             'residual_swing_deg': round(r.residual_swing_deg, 2)})
    print(json.dumps(rows, indent=1))


if __name__ == '__main__':
    main()
