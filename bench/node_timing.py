"""Planner node timing, measured side by side in one run on this machine.

1. Service latency, request to response, over 100 calls (planning from a given start, so
   nothing flies) and 10 calls that start flights.
2. Setpoint period jitter over --seconds (default 60) while 10 flights are planned, beside a
   plain Python loop in its own process that sleeps to absolute 20 ms deadlines: that loop is
   the machine's floor.

    python bench/node_timing.py [--seconds 60] [--calls 100] [--param NAME:=VALUE ...]

Prints JSON. The planner and the simulated vehicle run as separate processes.
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from ros_harness import NodeProcess, Probe  # noqa: E402

FLOOR = """
import sys, time
period, seconds, out = 0.02, float(sys.argv[1]), sys.argv[2]
t0 = time.monotonic(); wakes = []
k = 0
while time.monotonic() - t0 < seconds:
    k += 1
    due = t0 + k * period
    delay = due - time.monotonic()
    if delay > 0:
        time.sleep(delay)
    wakes.append(time.monotonic())
open(out, 'w').write('\\n'.join(repr(w) for w in wakes))
"""


def period_stats(times: np.ndarray, period: float = 0.02) -> dict:
    periods = np.diff(np.asarray(times))
    dev = np.abs(periods - period)
    missed = int(np.sum(np.maximum(np.round(periods / period) - 1, 0)))
    return {'ticks': int(len(times)), 'period_ms_median': round(1e3 * np.median(periods), 3),
            'abs_dev_ms_p50': round(1e3 * np.percentile(dev, 50), 3),
            'abs_dev_ms_p99': round(1e3 * np.percentile(dev, 99), 3),
            'abs_dev_ms_max': round(1e3 * dev.max(), 3), 'missed_ticks': missed}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--calls', type=int, default=100)
    parser.add_argument('--param', action='append', default=[], metavar='NAME:=VALUE',
                        help='a planner parameter, e.g. marker_rate_hz:=0 (repeatable)')
    args = parser.parse_args()
    planner_params = dict(p.split(':=', 1) for p in args.param)
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    tmp = Path('out/bench')
    tmp.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    sim = NodeProcess('sim_vehicle', '/bench', {}, tmp / 'sim.log')
    planner = NodeProcess('planner_node', '/bench', planner_params, tmp / 'planner.log')
    probe = Probe('/bench')
    rng = np.random.default_rng(0)
    report = {}
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 30.0)
        latencies = []
        for _ in range(args.calls):
            # z from 0.95 m: the hanging load (0.62 m below) must stay above the fence floor.
            start, goal = rng.uniform([-1.8, -1.8, 0.95], [1.8, 1.8, 2.2], (2, 3))
            t = time.perf_counter()
            path = probe.request(goal, start=start)
            latencies.append(time.perf_counter() - t)
            assert len(path.poses) > 0
        report['plan_only_latency_ms'] = {
            'calls': len(latencies), 'p50': round(1e3 * np.percentile(latencies, 50), 2),
            'p95': round(1e3 * np.percentile(latencies, 95), 2),
            'max': round(1e3 * max(latencies), 2)}

        floor_file = tmp / 'floor.txt'
        floor = subprocess.Popen([sys.executable, '-c', FLOOR, str(args.seconds),
                                  str(floor_file)])
        n0 = len(probe.setpoints)
        t_end = time.monotonic() + args.seconds
        flight_latencies = []
        goals = [(1.0, 1.0, 1.0), (-1.0, -1.0, 1.0)]
        interval = args.seconds / 10.0
        for k in range(10):
            t = time.perf_counter()
            assert len(probe.request(goals[k % 2]).poses) > 0
            flight_latencies.append(time.perf_counter() - t)
            probe.spin_until(lambda: False, max(0.0, min(interval, t_end - time.monotonic())))
        probe.spin_until(lambda: time.monotonic() > t_end, args.seconds)
        floor.wait(args.seconds + 30)
        stamps = np.array([s[1] for s in probe.setpoints[n0:]])
        stamps = stamps[stamps <= stamps[0] + args.seconds]
        report['flight_latency_ms'] = {'calls': 10,
                                       'p50': round(1e3 * np.percentile(flight_latencies, 50), 2),
                                       'max': round(1e3 * max(flight_latencies), 2)}
        node = period_stats(stamps)
        base = period_stats(np.array([float(x) for x in floor_file.read_text().split()]))
        report['setpoint_jitter'] = {'node': node, 'floor_sleep_loop': base,
                                     'p99_ratio_node_over_floor': round(
                                         node['abs_dev_ms_p99'] / max(base['abs_dev_ms_p99'],
                                                                      1e-6), 2)}
    finally:
        probe.destroy_node()
        planner.stop()
        sim.stop()
        rclpy.try_shutdown()
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
