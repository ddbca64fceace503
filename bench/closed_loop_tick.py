"""Cost of the closed loop in the node's hot paths, side by side with a trivial tick.

* one tick: the swing filter catches up on the poses since the last tick, predicts to the
  tick's time, the policy chooses its action, the commanded acceleration goes back to the
  filter (what ``SwingFeedback.tick`` and ``commanded`` do each 20 ms);
* for comparison in the same run, the cost of one open-loop plan sample
  (``FlightPlan.sample``), the open loop's whole per-tick work.

Poses arrive at 100 or 1000 Hz with 1 mm noise. Medians and 99th percentiles in
microseconds.

    python bench/closed_loop_tick.py [--ticks 3000]
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np

from swingfree_core.flight.geofence import Geofence
from swingfree_core.flight.plan import plan_flight
from swingfree_core.flight.swing_feedback import SwingFeedback
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file

PSI = Path(__file__).resolve().parents[1] / 'params' / 'psi_3d.yaml'


def run(rate: float, ticks: int) -> dict:
    planner = GreedyPlanner(load_psi_file(PSI))
    fence = Geofence((-3.0, -3.0, 0.0), (3.0, 3.0, 3.0))
    feedback = SwingFeedback(planner, fence, True, 30.0, 0.4, 0.001, 4.0)
    goal = np.array([1.0, 1.0, 1.0])
    start = np.zeros(10)
    start[:3] = (-1.0, -1.0, 1.0)
    plan = plan_flight(planner, start, goal, 15.0, ArrivalRule())
    feedback.start(goal, 0.0, 1, ArrivalRule())
    rng = np.random.default_rng(0)
    t, sp = 0.0, plan.sample(0.0)
    closed, opened = [], []
    per_tick = int(round(rate * 0.02))
    for k in range(ticks):
        for _ in range(per_tick):  # the poses of one tick, as the intake hands them over
            t += 1.0 / rate
            p = sp.position + rng.normal(0, 0.001, 3)
            feedback.add_pose(True, t, p)
            feedback.add_pose(False, t, p + np.array([0, 0, -0.62]) + rng.normal(0, 0.001, 3))
        now = t + 0.003
        a = time.perf_counter()
        result = feedback.tick(now, sp, True, 0.62, sp)
        feedback.commanded(now, result.setpoint.acceleration)
        closed.append(time.perf_counter() - a)
        a = time.perf_counter()
        plan.sample((k % len(plan.actions)) * plan.tau)
        opened.append(time.perf_counter() - a)
        sp = result.setpoint
        if result.abort:
            raise SystemExit(result.abort)

    def stats(x):
        x = np.array(x[50:]) * 1e6
        return {'p50_us': round(float(np.median(x)), 1),
                'p99_us': round(float(np.percentile(x, 99)), 1)}

    return {'mocap_hz': rate, 'closed_loop_tick': stats(closed),
            'open_loop_sample': stats(opened)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--ticks', type=int, default=3000)
    args = parser.parse_args()
    for rate in (100.0, 1000.0):
        print(json.dumps(run(rate, args.ticks)), flush=True)


if __name__ == '__main__':
    main()
