"""The PX4 bridge's stream, measured side by side in one run on this machine.

The planner and simulated vehicle fly 10 flights over --seconds (default 60) with
``px4_bridge`` attached; a separate process (``test/echo_messages.py``, what PX4's agent
would be) receives both the planner's ``setpoint`` and the bridge's TrajectorySetpoint and
OffboardControlMode, and stamps each on arrival. Beside them, a plain Python loop sleeping to
absolute 20 ms deadlines is the machine's floor.

Reported: |period - 20 ms| of the planner's setpoints and of the bridge's TrajectorySetpoints
as received (p50 / p99 / max, missed ticks), the floor's, the bridge's added latency
(TrajectorySetpoint arrival minus the arrival of the setpoint it converts, same receiving
process) and the keep-alive's gaps. The rule it is held to: the stream's p99 at most
max(1.5 x floor, 2 ms), and no more missed ticks than the floor.

    python bench/bridge_timing.py [--seconds 60]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
sys.path.insert(0, str(ROOT / 'bench'))
from interface_workspace import message_environment  # noqa: E402
from node_timing import FLOOR, period_stats  # noqa: E402
from ros_harness import Echo, NodeProcess, Probe  # noqa: E402

from swingfree_core.bridges.frames import enu_to_ned  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0)
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    out = Path('out/bench')
    out.mkdir(parents=True, exist_ok=True)
    ns, prefix = '/bt', '/bt/fmu/in'
    with tempfile.TemporaryDirectory() as work:
        env = message_environment(Path(work))
        rclpy.init()
        sim = NodeProcess('sim_vehicle', ns, {}, out / 'bt_sim.log')
        planner = NodeProcess('planner_node', ns, {}, out / 'bt_planner.log')
        bridge = NodeProcess('px4_bridge', ns, {'fmu_prefix': prefix}, out / 'bt_bridge.log',
                             env=env)
        echo = Echo({f'{ns}/setpoint': 'trajectory_msgs/msg/MultiDOFJointTrajectory',
                     f'{prefix}/trajectory_setpoint': 'px4_msgs/msg/TrajectorySetpoint',
                     f'{prefix}/offboard_control_mode': 'px4_msgs/msg/OffboardControlMode'},
                    env, buffered=True)
        probe = Probe(ns, poses=False)
        try:
            echo.wait_ready()  # buffered: 'ready' comes at once, the messages when it stops
            assert probe.spin_until(lambda: len(probe.setpoints) > 5, 30.0)
            floor_file = out / 'bt_floor.txt'
            floor = subprocess.Popen([sys.executable, '-c', FLOOR, str(args.seconds),
                                      str(floor_file)])
            t0 = time.monotonic()
            goals = [(1.0, 1.0, 1.0), (-1.0, -1.0, 1.0)]
            for k in range(10):
                assert len(probe.request(goals[k % 2]).poses) > 0
                probe.spin_until(lambda: False, max(0.0, min(args.seconds / 10,
                                                             t0 + args.seconds
                                                             - time.monotonic())))
            probe.spin_until(lambda: time.monotonic() > t0 + args.seconds, args.seconds)
            floor.wait(args.seconds + 30)
            t1 = t0 + args.seconds
        finally:
            probe.destroy_node()
            echo.stop()
            bridge.stop()
            planner.stop()
            sim.stop()
            rclpy.try_shutdown()

    def window(topic):
        return [m for m in echo.messages(topic) if t0 <= m['t'] <= t1]

    setpoints = window(f'{ns}/setpoint')
    px4 = window(f'{prefix}/trajectory_setpoint')
    modes = window(f'{prefix}/offboard_control_mode')
    # Pair each TrajectorySetpoint with the last setpoint received before it that it converts
    # (same NED position; a hold repeats its position, so the latest such arrival counts).
    events = sorted([(m['t'], 0, m) for m in setpoints] + [(m['t'], 1, m) for m in px4],
                    key=lambda e: (e[0], e[1]))
    last, latency = {}, []
    for t, kind, m in events:
        if kind == 0:
            tr = m['msg']['points'][0]['transforms'][0]['translation']
            last[tuple(np.round(enu_to_ned([tr['x'], tr['y'], tr['z']]), 4))] = t
        elif (key := tuple(np.round(m['msg']['position'], 4))) in last and \
                t - last[key] < 1.0:  # else the echo missed the setpoint it converts
            latency.append(t - last[key])
    latency_ms = 1e3 * np.array(latency)
    floor_stats = period_stats(np.array([float(x) for x in floor_file.read_text().split()]))
    stream = period_stats(np.array([m['t'] for m in px4]))
    gaps = np.diff([m['t'] for m in modes])
    report = {
        'seconds': args.seconds,
        'planner_setpoint_received': period_stats(np.array([m['t'] for m in setpoints])),
        'bridge_trajectory_setpoint_received': stream,
        'floor_sleep_loop': floor_stats,
        'bridge_p99_limit_ms': round(max(1.5 * floor_stats['abs_dev_ms_p99'], 2.0), 3),
        'bridge_added_latency_ms': {
            'paired': len(latency), 'unpaired': len(px4) - len(latency),
            'p50': round(float(np.median(latency_ms)), 3),
            'p99': round(float(np.percentile(latency_ms, 99)), 3),
            'max': round(float(latency_ms.max()), 3)},
        'keepalive_gap_s': {'count': len(modes), 'p50': round(float(np.median(gaps)), 4),
                            'max': round(float(gaps.max()), 4)},
    }
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
