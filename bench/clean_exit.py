"""Clean exit: both nodes stopped --tries times by each of SIGINT and SIGTERM, idle and
mid-flight, with logging on.

A try passes when the process exits with status 0 within 2 s of the signal, prints no
traceback or error, and (for the planner) its last flight's MCAP is finished and read by
rosbags. Tries alternate idle and mid-flight; the planner and the simulated vehicle are
signalled in turn, in the order of the try (planner first on even tries).

    python bench/clean_exit.py [--tries 50]
"""

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

import rclpy
from rosbags.highlevel import AnyReader

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from ros_harness import NodeProcess, Probe  # noqa: E402


def stop_one(proc: NodeProcess, sig: int) -> tuple[bool, str]:
    t0 = time.monotonic()
    proc.proc.send_signal(sig)
    try:
        proc.proc.wait(5.0)
    except Exception:  # noqa: BLE001 - a hang is a failure; kill it and go on
        proc.stop()
        return False, 'did not exit within 5 s'
    took = time.monotonic() - t0
    proc.stop()
    text = proc.output()
    if proc.proc.returncode != 0:
        return False, f'exit status {proc.proc.returncode}'
    if took > 2.0:
        return False, f'took {took:.2f} s'
    if 'Traceback' in text or 'Error' in text:
        return False, 'printed an error: ' + text[-400:]
    return True, f'{took:.3f}'


def one_try(n: int, sig: int, flying: bool, out: Path) -> dict:
    ns = f'/exit{n}'
    logs = out / f'logs{n}'
    sim = NodeProcess('sim_vehicle', ns, {'mocap_rate_hz': 200.0}, out / f'sim{n}.log')
    planner = NodeProcess('planner_node', ns, {'log_dir': str(logs)}, out / f'planner{n}.log')
    probe = Probe(ns, poses=False)
    result = {'try': n, 'signal': signal.Signals(sig).name, 'flying': flying}
    try:
        if not probe.spin_until(lambda: len(probe.setpoints) > 5, 30.0):
            result['setup'] = 'no setpoints'
            return result
        if flying:
            if len(probe.request((1.0, 1.0, 1.2)).poses) == 0:
                result['setup'] = 'plan refused'
                return result
            probe.spin_until(lambda: len(probe.events('flying')) > 0, 5.0)
            probe.spin_for(0.5 + 0.1 * (n % 10))  # a different moment of the flight each try
    finally:
        probe.destroy_node()
    order = [('planner_node', planner), ('sim_vehicle', sim)]
    for name, proc in (order if n % 2 == 0 else order[::-1]):
        result[name] = stop_one(proc, sig)
    files = sorted(logs.glob('*.mcap'))
    if flying:
        try:
            with AnyReader(files) as reader:
                count = sum(1 for _ in reader.messages())
            result['log'] = (len(files) == 1 and count > 50, f'{len(files)} file(s), {count}')
        except Exception as exc:  # noqa: BLE001 - an unreadable log is a failure
            result['log'] = (False, str(exc))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--tries', type=int, default=50)
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    out = Path('out/bench/clean_exit')
    out.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    summary, failures = {}, []
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            for n in range(args.tries):
                r = one_try(n + (1000 if sig == signal.SIGTERM else 0), sig, n % 2 == 1, out)
                for key in ('planner_node', 'sim_vehicle', 'log'):
                    if key not in r:
                        continue
                    entry = summary.setdefault(f"{key} {r['signal']}", {'tries': 0, 'ok': 0,
                                                                        'seconds': []})
                    entry['tries'] += 1
                    entry['ok'] += bool(r[key][0])
                    if key != 'log' and r[key][0]:
                        entry['seconds'].append(float(r[key][1]))
                    if not r[key][0]:
                        failures.append(r)
                if 'setup' in r:
                    failures.append(r)
    finally:
        rclpy.try_shutdown()
    for entry in summary.values():
        secs = sorted(entry.pop('seconds'))
        if secs:
            entry['exit_s_median'] = round(secs[len(secs) // 2], 3)
            entry['exit_s_max'] = round(secs[-1], 3)
    print(json.dumps({'tries_per_signal': args.tries, 'results': summary,
                      'failures': failures[:10]}, indent=1))


if __name__ == '__main__':
    main()
