"""Cost of turning one setpoint into the autopilot's message, side by side with what the
planner pays to build its own setpoint message each tick (``make_setpoint``).

Per setpoint, medians and 99th percentiles in microseconds over --n calls of each, the kinds
interleaved so that the machine's noise falls on all alike:

* ``px4_fields``: :func:`trajectory_setpoint` + :func:`offboard_control_mode` (pure core);
* ``px4_message``: the same, plus building the px4_msgs messages (what ``px4_bridge`` does);
* ``crazyflie_fields`` / ``crazyflie_message``: :func:`full_state`, then the FullState message;
* ``planner_setpoint``: ``make_setpoint``, the planner's MultiDOFJointTrajectory.

The message packages come from the user's workspace if sourced, else the test stand-ins are
built with colcon first (test/interfaces), and the run happens in a child process that can
load them.

    python bench/bridge_conversion.py [--n 20000]
"""

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

from interleaved import time_interleaved

ROOT = Path(__file__).resolve().parents[1]


def measure(n: int) -> dict:
    from crazyflie_interfaces.msg import FullState
    from px4_msgs.msg import OffboardControlMode, TrajectorySetpoint

    from swingfree_core.bridges.crazyflie import full_state
    from swingfree_core.bridges.px4 import offboard_control_mode, trajectory_setpoint
    from swingfree_ros.conversions import make_setpoint
    from swingfree_ros.crazyflie_bridge import full_state_message

    def px4_fields(p, v, a, t):
        trajectory_setpoint(p, v, a, t, math.nan)
        offboard_control_mode(t)

    def px4_message(p, v, a, t):
        sp = trajectory_setpoint(p, v, a, t, math.nan)
        TrajectorySetpoint(timestamp=sp.timestamp, position=sp.position, velocity=sp.velocity,
                           acceleration=sp.acceleration, jerk=sp.jerk, yaw=sp.yaw,
                           yawspeed=sp.yawspeed)
        OffboardControlMode(**offboard_control_mode(t))

    def crazyflie_fields(p, v, a, t):
        full_state(p, v, a, t, 0.5)

    def crazyflie_message(p, v, a, t):  # what CrazyflieBridge.send does
        full_state_message(FullState, full_state(p, v, a, t, 0.5), 'world')

    def planner_setpoint(p, v, a, t):
        make_setpoint('world', t, p, v, a, t)

    out = time_interleaved({f.__name__: f for f in (
        px4_fields, px4_message, crazyflie_fields, crazyflie_message, planner_setpoint)}, n)
    base = out['planner_setpoint']['p50_us']
    for name in out:
        out[name]['p50_vs_planner_setpoint'] = round(out[name]['p50_us'] / base, 2)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--n', type=int, default=20000)
    parser.add_argument('--child', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps({'n': args.n, 'python': sys.version.split()[0], **measure(args.n)}))
        return
    sys.path.insert(0, str(ROOT / 'test'))
    from interface_workspace import message_environment
    # The message packages are built once, in the cache the tests share.
    subprocess.run([sys.executable, __file__, '--n', str(args.n), '--child'],
                   env=message_environment(), check=True)


if __name__ == '__main__':
    os.environ.setdefault('PYTHONUNBUFFERED', '1')
    main()
