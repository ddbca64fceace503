"""``make demo``: the whole job in simulation, as a user would run it.

1. ``swingfree plan`` from (-2, -2, 1) with the shipped psi (the coupled preset, with and
   without the minimum-time approach, and the paper's): summary and plot.
2. ``sim_vehicle`` (the MuJoCo quadrotor: rotors, attitude control, a cable that can go
   slack) and ``planner_node`` as separate processes (what ``ros2 run`` starts), the planner
   logging every flight to MCAP.
3. ``mission`` flies params/mission_9.yaml in closed loop, the load knocked once on the way
   to waypoint 4, and prints a line per waypoint: the residual swing is the largest from 3 s
   to 6 s after arrival.
4. ``swingfree compare`` replays the mission's flight logs: flown against predicted swing,
   and the node's swing estimate against the mocap, with a figure per flight and one HTML
   page of them all (``out/demo/report.html``).

Everything lands in ``out/demo/``. ROS_DOMAIN_ID is taken from the environment, or picked
from the process id so the demo does not talk to other ROS 2 systems on the network.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

BIN = Path(sys.executable).parent
REPO = Path(__file__).resolve().parents[1]


def _run(args: list[str], **kwargs) -> int:
    print(f"\n$ {' '.join(str(a) for a in args)}", flush=True)
    return subprocess.run(args, **kwargs).returncode


def main() -> int:
    out = Path(os.environ.get('SWINGFREE_DEMO_OUT', REPO / 'out' / 'demo'))
    flights = out / 'flights'
    flights.mkdir(parents=True, exist_ok=True)
    # Each run shows its own flights only: drop the last run's logs and their plots.
    for old in [*flights.glob('*.mcap'), *(out / 'compare').glob('*_compare.png')]:
        old.unlink()
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    params = REPO / 'params'

    print('== 1. one plan from (-2, -2, 1) to the origin, paper model: the coupled preset '
          "(10 deg swing budget, 1.2 s settle), with the minimum-time approach, then the "
          "paper's ==")
    _run([BIN / 'swingfree', 'plan', '--psi', params / 'psi_coupled.yaml', '--max-swing-deg',
          '10', '--settle', '1.2', '--start', '-2', '-2', '1',
          '--out', out / 'plan.csv', '--plot', out / 'plan.png'])
    _run([BIN / 'swingfree', 'plan', '--psi', params / 'psi_coupled.yaml', '--max-swing-deg',
          '10', '--settle', '1.2', '--min-time', '12', '--start', '-2', '-2', '1',
          '--plot', out / 'plan_min_time.png'])
    _run([BIN / 'swingfree', 'plan', '--psi', params / 'psi_3d.yaml', '--start', '-2', '-2',
          '1', '--plot', out / 'plan_paper.png'])

    print(f"\n== 2. simulated quadrotor (MuJoCo) + planner (ROS_DOMAIN_ID="
          f"{env['ROS_DOMAIN_ID']}) ==")
    nodes = []
    for exe, extra in (('sim_vehicle', ['--params-file', params / 'sim_vehicle.yaml',
                                        '-p', 'physics:=mujoco']),
                       ('planner_node', ['--params-file', params / 'planner.yaml',
                                         '-p', f'log_dir:={flights}'])):
        log = open(out / f'{exe}.log', 'w')
        nodes.append((subprocess.Popen([BIN / exe, '--ros-args', *extra], env=env,
                                       stdout=log, stderr=subprocess.STDOUT), log))
        print(f'started {exe} (pid {nodes[-1][0].pid}), log {out / (exe + ".log")}')
    try:
        print('\n== 3. the nine-waypoint mission, closed loop, one knock ==')
        status = _run([BIN / 'mission', '--waypoints', params / 'mission_9.yaml', '--hold',
                       '6', '--settle', '3', '--knock', '4'], env=env)
    finally:
        for proc, _ in nodes:
            proc.send_signal(signal.SIGINT)
        for proc, log in nodes:
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
            log.close()

    print('\n== 4. replay: flown swing against the plan, cubic and DP; the estimate ==')
    logs = sorted(flights.glob('*.mcap'))
    if not logs:
        print('no flight logs were written', file=sys.stderr)
        return 1
    _run([BIN / 'swingfree', 'compare', flights, '--out', out / 'compare', '--html',
          out / 'report.html'])
    print(f'\nplan plot: {out / "plan.png"}; report: {out / "report.html"}; to watch a flight, '
          f'open {logs[0]} in Foxglove with the layout foxglove/swingfree.json')
    return status


if __name__ == '__main__':
    sys.exit(main())
