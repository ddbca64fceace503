"""Soak: the nine-waypoint mission flown again and again for --minutes, with logging on.

The simulated vehicle, the planner and each mission run are separate processes, as on a
ground station; a plain 50 Hz sleep loop runs beside them as the machine's floor. Measured:

* memory (RSS) of the planner and the simulated vehicle, sampled every 10 s; growth is the
  median of the last minute's samples minus the median of the first minute's after the
  first mission (start-up allocations excluded);
* the setpoint stream: periods from the message stamps, missed ticks, against the floor;
* every flight log: read back by rosbags and by our reader.

    python bench/soak.py [--minutes 30]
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
from rosbags.highlevel import AnyReader

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from node_timing import FLOOR, period_stats  # noqa: E402
from ros_harness import BIN, NodeProcess, Probe  # noqa: E402

from swingfree_core.logs.reader import read_flight_log  # noqa: E402

MISSION = Path(__file__).resolve().parents[1] / 'params' / 'mission_9.yaml'


def rss_mib(pid: int) -> float:
    """Resident set size of a process [MiB] (Linux /proc)."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return float('nan')


def growth(samples: list[tuple[float, float]], t_first: float, window: float = 60.0) -> dict:
    """RSS at the start (after ``t_first``) and the end, each the median over ``window``."""
    t = np.array([s[0] for s in samples])
    m = np.array([s[1] for s in samples])
    early = m[(t >= t_first) & (t < t_first + window)]
    late = m[t >= t[-1] - window]
    start, end = float(np.median(early)), float(np.median(late))
    return {'start_mib': round(start, 2), 'end_mib': round(end, 2),
            'max_mib': round(float(m.max()), 2), 'growth_mib': round(end - start, 2)}


def readable(files: list[Path]) -> dict:
    bad = []
    messages = 0
    for f in files:
        try:
            with AnyReader([f]) as reader:
                messages += sum(1 for _ in reader.messages())
            log = read_flight_log(f)
            if log.truncated or not log.paths:
                bad.append(f'{f.name}: truncated={log.truncated}, plans={len(log.paths)}')
        except Exception as exc:  # noqa: BLE001 - every unreadable file is counted
            bad.append(f'{f.name}: {exc}')
    return {'files': len(files), 'unreadable': bad, 'messages': messages}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--minutes', type=float, default=30.0)
    args = parser.parse_args()
    seconds = 60.0 * args.minutes
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    out = Path('out/bench/soak')
    logs = out / 'flights'
    logs.mkdir(parents=True, exist_ok=True)
    for old in logs.glob('*.mcap'):
        old.unlink()
    rclpy.init()
    sim = NodeProcess('sim_vehicle', '/soak', {}, out / 'sim.log')
    planner = NodeProcess('planner_node', '/soak', {'log_dir': str(logs),
                                                   'log_after_arrival': 1.0},
                          out / 'planner.log')
    probe = Probe('/soak', poses=False)
    pids = {'planner_node': planner.proc.pid, 'sim_vehicle': sim.proc.pid}
    memory: dict[str, list] = {name: [] for name in pids}
    missions = {'runs': 0, 'failed': 0, 'waypoints_failed': 0}
    t_first_done = None
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 30.0)
        floor = subprocess.Popen([sys.executable, '-c', FLOOR, str(seconds),
                                  str(out / 'floor.txt')])
        n0 = len(probe.setpoints)
        t0 = time.monotonic()
        next_sample = t0
        while time.monotonic() - t0 < seconds:
            mission = subprocess.Popen(
                [str(BIN / 'mission'), '--waypoints', str(MISSION), '--hold', '1.0', '--json',
                 '--ros-args', '-r', '__ns:=/soak'], stdout=subprocess.PIPE, text=True)
            if not (planner.alive() and sim.alive()):
                raise SystemExit(f'a node died: planner {planner.proc.returncode}, '
                                 f'sim_vehicle {sim.proc.returncode}')
            while mission.poll() is None:  # the probe keeps taking setpoints meanwhile
                probe.spin_for(0.5)
                if time.monotonic() >= next_sample:
                    for name, pid in pids.items():
                        memory[name].append((time.monotonic() - t0, rss_mib(pid)))
                    next_sample += 10.0
            results = json.loads(mission.stdout.read() or '[]')
            missions['runs'] += 1
            missions['failed'] += mission.returncode != 0
            missions['waypoints_failed'] += sum(not r['ok'] for r in results)
            if t_first_done is None:
                t_first_done = time.monotonic() - t0
        floor.wait(120)
        probe.spin_until(lambda: (probe.last_status(heartbeat=True) or {}).get(
            'log_stats', {}).get('open') is False, 10.0)
        beat = probe.last_status(heartbeat=True)
        stamps = np.array([s[1] for s in probe.setpoints[n0:]])
        stamps = stamps[stamps <= stamps[0] + seconds]
    finally:
        probe.destroy_node()
        codes = {'planner_node': planner.stop(), 'sim_vehicle': sim.stop()}
        rclpy.try_shutdown()
    floor_stats = period_stats(np.array([float(x) for x in
                                         (out / 'floor.txt').read_text().split()]))
    node_stats = period_stats(stamps)
    report = {
        'minutes': args.minutes, 'missions': missions, 'exit_codes': codes,
        'memory': {name: growth(samples, t_first_done) for name, samples in memory.items()},
        'setpoint_stream_received': node_stats, 'stream_thread_own_count': beat['stream'],
        'floor_sleep_loop': floor_stats,
        'p99_ratio_node_over_floor': round(node_stats['abs_dev_ms_p99']
                                           / max(floor_stats['abs_dev_ms_p99'], 1e-6), 2),
        'recorder': beat['log_stats'], 'logs': readable(sorted(logs.glob('*.mcap'))),
    }
    (out / 'result.json').write_text(json.dumps(report, indent=1))
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
