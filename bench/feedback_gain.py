"""The closed loop's observer gain on both plants: from (-2,-2,1) and over the mission, with
every measurement taken as it is (gain 1, version 0.3.0) and with the default.

    python bench/feedback_gain.py [--gains 1.0 0.05]

Prints one line per gain and plant (core simulation, true-state figures; residual: the
largest swing 3-6 s after arrival).
"""

import argparse

import yaml

from swingfree_core.defaults import SWING_FEEDBACK_GAIN
from swingfree_core.evaluation.flight_sim import Disturbances, fly_waypoints
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.resources import params_dir


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--gains', type=float, nargs='+', default=[1.0, SWING_FEEDBACK_GAIN])
    args = parser.parse_args()
    planner = GreedyPlanner(load_psi_file(params_dir() / 'psi_3d.yaml'))
    doc = yaml.safe_load((params_dir() / 'mission_9.yaml').read_text())
    for gain in args.gains:
        for plant in ('point', 'mujoco'):
            (single,) = fly_waypoints(planner, (-2, -2, 1), [(0, 0, 1)], 'closed_loop',
                                      Disturbances(plant=plant), feedback_gain=gain)
            mission = fly_waypoints(planner, doc['start'], doc['waypoints'], 'closed_loop',
                                    Disturbances(plant=plant), feedback_gain=gain)
            residuals = [s.residual_swing_deg for s in mission]
            print(f'gain {gain:g}, {plant}: from (-2,-2,1) max {single.max_swing_deg:.2f} '
                  f'residual {single.residual_swing_deg:.3f} deg, arrival '
                  f'{single.arrival_time_s}; mission residual {min(residuals):.2f}-'
                  f'{max(residuals):.2f} deg, '
                  f'{sum(s.arrival_time_s is not None for s in mission)}/9 arrived', flush=True)


if __name__ == '__main__':
    main()
