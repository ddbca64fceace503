"""The closed loop when the ground station misses setpoint ticks: a share of the node's ticks
never come, at random, and the vehicle flies the last setpoint through each gap (what a
loaded machine does to the 50 Hz stream, and what PX4 and a Crazyflie do with a stale
setpoint). The paper preset and the coupled preset (10 deg, 1.2 s settle), closed loop,
from two starts, the load knocked 2 s in, 0.5 mm mocap noise and 10 ms latency; the core
simulation's true state.

    python bench/missed_ticks.py [--shares 0 0.1 0.3 0.5 0.7] [--seeds 4] [--plant point]

One line per preset and share: max swing (mean, worst), residual swing 3-6 s after arrival
(median, worst) and arrival time (median, worst; 99: none).
"""

import argparse

import numpy as np

from swingfree_core.evaluation.flight_sim import Disturbances, fly_waypoints
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.resources import params_dir

FLIGHTS = (((-2.0, -2.0, 1.0), (0.0, 0.0, 1.0)), ((1.5, -1.0, 1.6), (-0.5, 1.0, 0.9)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--shares', type=float, nargs='+', default=[0.0, 0.1, 0.3, 0.5, 0.7])
    parser.add_argument('--seeds', type=int, default=4)
    parser.add_argument('--plant', choices=('point', 'mujoco'), default='point')
    args = parser.parse_args()
    presets = {'paper': GreedyPlanner(load_psi_file(params_dir() / 'psi_3d.yaml')),
               'coupled': GreedyPlanner(load_psi_file(params_dir() / 'psi_coupled.yaml'),
                                        max_swing_deg=10.0, settle_s=1.2)}
    for name, planner in presets.items():
        for share in args.shares:
            rows = []
            for seed in range(args.seeds):
                for start, goal in FLIGHTS:
                    (seg,) = fly_waypoints(planner, start, [goal], 'closed_loop', Disturbances(
                        missed_ticks=share, seed=seed, knock_at=2.0, noise_std=0.0005,
                        latency=0.01, plant=args.plant))
                    rows.append((seg.max_swing_deg, seg.residual_swing_deg,
                                 99.0 if seg.arrival_time_s is None else seg.arrival_time_s))
            a = np.array(rows)
            print(f'{name}, {args.plant}, {share:.0%} missed: max swing {a[:, 0].mean():.1f} / '
                  f'{a[:, 0].max():.1f} deg, residual {np.nanmedian(a[:, 1]):.2f} / '
                  f'{np.nanmax(a[:, 1]):.2f} deg, arrival {np.median(a[:, 2]):.2f} / '
                  f'{a[:, 2].max():.2f} s', flush=True)


if __name__ == '__main__':
    main()
