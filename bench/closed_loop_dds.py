"""Open loop against closed loop through the real processes: sim_vehicle and planner_node
over Fast DDS, from (-2, -2, 1) to (0, 0, 1), for the nominal, cable, knock and latency cases.

Residual swing is measured from the mocap poses the probe receives: the largest swing from
3 s to 6 s after the plan's nominal end. The knock is 0.43 m/s across the cable (40 deg/s on
0.62 m), sent on disturbance/knock 3 s into the flight.

    python bench/closed_loop_dds.py [--repeat 1] [--physics point|mujoco]
"""

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import Vector3

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from ros_harness import NodeProcess, Probe  # noqa: E402

START, GOAL = (-2.0, -2.0, 1.0), (0.0, 0.0, 1.0)
CASES = {'nominal': {}, 'cable 0.45 m': {'cable_length': 0.45},
         'cable 0.80 m': {'cable_length': 0.80}, 'knock 40 deg/s at 3 s': {},
         'latency 20 ms': {'latency': 0.02}, 'latency 50 ms': {'latency': 0.05}}


def swing_deg(probe, t0: float, t1: float) -> np.ndarray:
    swing = probe.pair_swing_deg(t0, t1)
    return swing if len(swing) >= 10 else np.array([np.nan])


def fly(n: int, case: str, execution: str, out: Path, physics: str = 'point') -> dict:
    ns = f'/cl{n}'
    sim = NodeProcess('sim_vehicle', ns, {'initial_position': START, 'physics': physics,
                                          **CASES[case]}, out / f'sim{n}.log')
    planner = NodeProcess('planner_node', ns, {'execution': execution,
                                               'geofence_min': (-2.5, -2.5, 0.0),
                                               'geofence_max': (2.5, 2.5, 2.5)},
                          out / f'planner{n}.log')
    probe = Probe(ns)
    knock = probe.create_publisher(Vector3, 'disturbance/knock', 10)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5 and probe.load, 30.0)
        assert len(probe.request(GOAL).poses) > 0, planner.output()[-2000:]
        assert probe.spin_until(lambda: probe.events('flying'), 5.0)
        flying = probe.events('flying')[0]
        t0, duration = flying['plan_start'], flying['plan_duration']
        if case.startswith('knock'):
            probe.spin_until(lambda: probe.vehicle[-1][0] > t0 + 3.0, 10.0)
            knock.publish(Vector3(x=0.0, y=0.43, z=0.0))
        probe.spin_until(lambda: probe.vehicle[-1][0] > t0 + duration + 6.0, 40.0)
        during = swing_deg(probe, t0, t0 + duration)
        after = swing_deg(probe, t0 + duration + 3.0, t0 + duration + 6.0)
        final = np.linalg.norm(np.asarray(probe.vehicle[-1][1]) - GOAL)
        aborted = [s['reason'] for s in probe.events('aborted')]
    finally:
        probe.destroy_node()
        sim.stop()
        planner.stop()
    return {'case': case, 'execution': execution, 'physics': physics,
            'max_swing_deg': round(float(np.max(during)), 3),
            'residual_swing_deg': round(float(np.max(after)), 3),
            'plan_duration_s': duration, 'final_distance_m': round(float(final), 4),
            'aborted': aborted}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=1)
    parser.add_argument('--physics', choices=('point', 'mujoco'), default='point')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    out = Path('out/bench/closed_loop_dds')
    out.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    rows, n = [], 0
    try:
        for _ in range(args.repeat):
            for case in CASES:
                for execution in ('open_loop', 'closed_loop'):
                    rows.append(fly(n, case, execution, out, args.physics))
                    n += 1
                    print(json.dumps(rows[-1]), flush=True)
    finally:
        rclpy.try_shutdown()
    (out / f'result_{args.physics}.json').write_text(json.dumps(rows, indent=1))


if __name__ == '__main__':
    main()
