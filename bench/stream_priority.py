"""The setpoint stream under SCHED_FIFO (``thread_priority``) against the normal scheduler, on
a busy machine, side by side in one run: rounds alternate the two settings.

Two loads, each with the planner flying back and forth (a plan about every 7 s):

* ``busy``: one simulated vehicle and one planner, beside ``--busy`` processes that spin
  (another program hogging the ground station);
* ``pairs``: two simulated vehicles and two planners in their own namespaces, mocap at
  50 Hz (the project's own processes filling the machine, as in
  ``test_two_namespaced_planners_do_not_interfere``).

For each round: the ticks the planners' streams missed over ``--seconds`` (their heartbeat
counts), and the ticks the simulators' loops missed over their lives (their exit line).
``--blas all`` compares instead, at normal priority, the nodes as they are (BLAS on one
thread) with the nodes as they were before that (BLAS on every core: the limit skipped).

    python bench/stream_priority.py [--seconds 20] [--rounds 3] [--priority 50] [--busy 1]
        [--loads busy pairs] [--blas all]

Prints JSON: each round's shares, then the median share of each load and setting.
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
from ros_harness import NodeProcess, Probe, spin_until  # noqa: E402

SPIN = 'import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end: pass'
GOALS = ((1.0, 1.0, 1.2), (-1.0, -1.0, 1.0))
SIM_EXIT = re.compile(r'(\d+) ticks, (\d+) missed')
#: A node started with its BLAS left on every core, as before the nodes limited it.
UNLIMITED = """#!{python}
import sys
import swingfree_ros.runner
swingfree_ros.runner.single_threaded_blas = lambda: 0
from swingfree_ros.{node} import main
sys.exit(main())
"""


def executable(node: str, blas: str, tmp: Path) -> str:
    """The node's executable, or with ``blas == 'all'`` a launcher that skips the limit."""
    if blas == 'one':
        return node
    path = tmp / f'{node}_unlimited_blas'
    path.write_text(UNLIMITED.format(python=sys.executable, node=node))
    path.chmod(0o755)
    return str(path.resolve())  # NodeProcess joins it to the bin folder: absolute stays


def stream_counts(probe: Probe) -> tuple[int, int]:
    stream = probe.last_status(heartbeat=True)['stream']
    return stream['ticks'], stream['missed']


def one_round(load: str, priority: int, seconds: float, busy: int, tmp: Path,
              blas: str = 'one') -> dict:
    names = ['/sp1'] if load == 'busy' else ['/sp1', '/sp2']
    sim_params = {} if load == 'busy' else {'mocap_rate_hz': 50.0}
    spinners = [subprocess.Popen([sys.executable, '-c', SPIN.format(seconds=seconds + 60)])
                for _ in range(busy if load == 'busy' else 0)]
    sims, planners, probes = [], [], []
    try:
        for ns in names:
            sims.append(NodeProcess(executable('sim_vehicle', blas, tmp), ns, sim_params,
                                    tmp / f'{ns[1:]}_sim.log'))
            planners.append(NodeProcess(executable('planner_node', blas, tmp), ns,
                                        {'thread_priority': priority},
                                        tmp / f'{ns[1:]}_planner.log'))
            probes.append(Probe(ns, poses=False))
            assert probes[-1].spin_until(
                lambda p=probes[-1]: p.last_status(heartbeat=True) is not None, 60.0)
        before = [stream_counts(p) for p in probes]
        end = time.monotonic() + seconds
        k = 0
        while time.monotonic() < end:
            for probe in probes:
                try:
                    probe.plan(GOALS[k % 2], deadline=5.0)
                except AssertionError:  # refused for stale mocap: counted in the misses
                    pass
            k += 1
            spin_until(probes, lambda: False, max(0.0, min(7.0, end - time.monotonic())))
        spin_until(probes, lambda: False, 1.2)  # one more heartbeat
        after = [stream_counts(p) for p in probes]
    finally:
        for probe in probes:
            probe.destroy_node()
        for node in planners + sims:
            node.stop()
        for spinner in spinners:
            spinner.kill()
            spinner.wait()
    ticks = sum(a[0] - b[0] for a, b in zip(after, before))
    missed = sum(a[1] - b[1] for a, b in zip(after, before))
    sim_ticks = sim_missed = 0
    for sim in sims:
        found = SIM_EXIT.findall(sim.output())
        if found:
            sim_ticks += int(found[-1][0])
            sim_missed += int(found[-1][1])
    return {'load': load, 'priority': priority, 'blas': blas,
            'planner_missed_share': round(missed / max(ticks + missed, 1), 4),
            'sim_missed_share': round(sim_missed / max(sim_ticks + sim_missed, 1), 4)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0)
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--priority', type=int, default=50)
    parser.add_argument('--busy', type=int, default=1)
    parser.add_argument('--loads', nargs='+', choices=('busy', 'pairs'),
                        default=['busy', 'pairs'])
    parser.add_argument('--blas', choices=('one', 'all'), default='one')
    args = parser.parse_args()
    # Each setting as (thread priority, BLAS threads), alternated round by round.
    settings = [(0, 'one'), (args.priority, 'one')] if args.blas == 'one' else \
        [(0, 'all'), (0, 'one')]
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 50))
    tmp = Path('out/bench/stream_priority')
    tmp.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    rounds = []
    try:
        for load in args.loads:
            for _ in range(args.rounds):
                for priority, blas in settings:
                    rounds.append(one_round(load, priority, args.seconds, args.busy, tmp, blas))
                    print(json.dumps(rounds[-1]), file=sys.stderr, flush=True)
    finally:
        rclpy.try_shutdown()
    medians = {}
    for load in args.loads:
        for priority, blas in settings:
            mine = [r for r in rounds if r['load'] == load and r['priority'] == priority
                    and r['blas'] == blas]
            medians[f'{load}, priority {priority}, BLAS on {blas}'] = {
                key: round(float(np.median([r[key] for r in mine])), 4)
                for key in ('planner_missed_share', 'sim_missed_share')}
    print(json.dumps({'rounds': rounds, 'medians': medians}, indent=1))


if __name__ == '__main__':
    main()
