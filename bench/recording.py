"""Flight recording under load: 2 x 1000 Hz poses and 50 Hz setpoints for --minutes.

The simulated vehicle publishes its mocap at 1000 Hz; the planner flies back and forth
between two waypoints without pause, logging every flight. At the end the node's own counts
(poses received, messages queued, written and dropped by the recorder) are compared with the
messages found in the files, and the setpoint stream's periods (from the message stamps)
are compared with a plain sleep loop run beside it.

    python bench/recording.py [--minutes 10]
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from node_timing import FLOOR, period_stats  # noqa: E402
from ros_harness import NodeProcess, Probe  # noqa: E402

from swingfree_core.logs.reader import read_flight_log  # noqa: E402


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far [s] (Linux /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--rate', type=float, default=1000.0, help='mocap rate [Hz]')
    args = parser.parse_args()
    seconds = 60.0 * args.minutes
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    out = Path('out/bench/recording')
    logs = out / 'flights'
    logs.mkdir(parents=True, exist_ok=True)
    for old in logs.glob('*.mcap'):
        old.unlink()
    rclpy.init()
    sim = NodeProcess('sim_vehicle', '/rec', {'mocap_rate_hz': args.rate}, out / 'sim.log')
    planner = NodeProcess('planner_node', '/rec', {'log_dir': str(logs),
                                                  'log_after_arrival': 0.5},
                          out / 'planner.log')
    # The client takes no poses: a mission script does not, and a Python subscriber to the
    # 1000 Hz stream would be a third process loading the two cores.
    probe = Probe('/rec', poses=False)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 30.0)
        floor = subprocess.Popen([sys.executable, '-c', FLOOR, str(seconds),
                                  str(out / 'floor.txt')])
        n0 = len(probe.setpoints)
        pids = {'sim_vehicle': sim.proc.pid, 'planner_node': planner.proc.pid,
                'client': os.getpid()}
        cpu0 = {name: cpu_seconds(pid) for name, pid in pids.items()}
        t_end = time.monotonic() + seconds
        goals, k, flights, done = [(1.0, 1.0, 1.0), (-1.0, -1.0, 1.5)], 0, 0, 0

        def arrived_after(known):
            return any(s['state'] == 'arrived' and s['plan_id'] > known
                       for s in probe.events('arrived'))

        while time.monotonic() < t_end:
            assert len(probe.request(goals[k % 2]).poses) > 0
            flights += 1
            probe.spin_until(lambda d=done: arrived_after(d) or time.monotonic() > t_end, 30.0)
            done = max([s['plan_id'] for s in probe.events('arrived')] or [0])
            k += 1
        cpu = {name: round(100 * (cpu_seconds(pid) - cpu0[name]) / seconds, 1)
               for name, pid in pids.items()}
        floor.wait(60)

        def settled():
            # The final flight has arrived, its log is closed and the writer has caught up.
            beat = probe.last_status(heartbeat=True)
            stats = beat['log_stats'] if beat else {}
            return (stats.get('files') == flights and stats.get('backlog') == 0
                    and stats.get('open') is False
                    and stats.get('written', 0) + stats.get('dropped', 0) == stats['queued']
                    and arrived_after(flights - 1))

        probe.spin_until(settled, 60.0)
        beat = probe.last_status(heartbeat=True)
        stamps = np.array([s[1] for s in probe.setpoints[n0:]])
        stamps = stamps[stamps <= stamps[0] + seconds]
    finally:
        probe.destroy_node()
        planner.stop()
        sim.stop()
        rclpy.try_shutdown()
    # The simulated vehicle's own account (logged at shutdown): how many pose pairs it sent
    # and how many of its 1 ms ticks it missed on the loaded machine.
    found = re.search(r'mocap: (\d+) pose pairs published in ([\d.]+) s; (\d+) ticks, (\d+) '
                      r'missed', (out / 'sim.log').read_text())
    sim_account = (dict(zip(('pose_pairs_published', 'seconds', 'ticks', 'missed_ticks'),
                            (int(found[1]), float(found[2]), int(found[3]), int(found[4]))))
                   if found else None)
    in_files, poses_in_files, covered_s = 0, 0, 0.0
    for f in sorted(logs.glob('*.mcap')):
        log = read_flight_log(f)
        in_files += log.message_count
        poses_in_files += len(log.vehicle) + len(log.load)
        covered_s += sum(float(p[-1, 0] - p[0, 0]) for p in (log.vehicle, log.load) if len(p))
    floor_stats = period_stats(np.array([float(x) for x in
                                         (out / 'floor.txt').read_text().split()]))
    node_stats = period_stats(stamps)
    print(json.dumps({
        'minutes': args.minutes, 'mocap_rate_hz': args.rate, 'flights': flights,
        'node_poses_received': beat['poses_received'],
        'pose_rate_received_hz': round(beat['poses_received'] / 2 / seconds, 1),
        'poses_per_intake_wake': round(beat['poses_received'] / max(beat['mocap_wakes'], 1), 2),
        'recorder': beat['log_stats'], 'messages_in_files': in_files,
        'poses_in_files': poses_in_files,
        'poses_in_files_per_second_of_flight_per_body': round(poses_in_files / covered_s, 1),
        'sim_vehicle': sim_account,
        'setpoint_stream_received': node_stats,
        'stream_thread_own_count': beat['stream'], 'floor_sleep_loop': floor_stats,
        'cpu_percent_of_one_core': cpu,
        'p99_ratio_node_over_floor': round(node_stats['abs_dev_ms_p99']
                                           / max(floor_stats['abs_dev_ms_p99'], 1e-6), 2),
    }, indent=1))


if __name__ == '__main__':
    main()
