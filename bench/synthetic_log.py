"""Write a synthetic 10-minute flight log (2 x 1000 Hz poses, 50 Hz setpoints) and time
`swingfree compare` on it. Usage: python bench/synthetic_log.py [--minutes 10] [--out FILE]"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rclpy.serialization import serialize_message  # noqa: E402

from swingfree_core.dynamics.state import load_offset  # noqa: E402
from swingfree_ros.conversions import make_path, make_setpoint  # noqa: E402
from swingfree_ros.flight_recorder import _FlightFile  # noqa: E402


def pose(t, p):
    msg = PoseStamped()
    msg.header.frame_id = 'world'
    msg.header.stamp = Time(sec=int(t), nanosec=int((t % 1) * 1e9))
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in p)
    msg.pose.orientation.w = 1.0
    return msg


def write(path: Path, minutes: float) -> dict:
    f = _FlightFile(path, {'cable_length': 0.62})
    t0 = 1.8e9
    n = int(minutes * 60 * 1000)
    t = t0 + np.arange(n) / 1000.0
    vehicle = np.stack([np.sin(0.1 * (t - t0)), np.cos(0.1 * (t - t0)), np.ones(n)], -1)
    eta = 0.1 * np.stack([np.sin(4 * (t - t0)), np.cos(4 * (t - t0))], -1)
    load = vehicle + load_offset(eta, 0.62)
    plan_t = np.arange(0, 15, 0.02)
    f.write('/planned_path', 'nav_msgs/msg/Path',
            serialize_message(make_path('world', t0, 0.02, vehicle[:750:1][:len(plan_t)])),
            int(t0 * 1e9), int(t0 * 1e9))
    f.write('/predicted_load_path', 'nav_msgs/msg/Path',
            serialize_message(make_path('world', t0, 0.02, load[:len(plan_t)])),
            int(t0 * 1e9), int(t0 * 1e9))
    for k in range(n):
        ns = int(t[k] * 1e9)
        f.write('/vehicle/pose', 'geometry_msgs/msg/PoseStamped',
                serialize_message(pose(t[k], vehicle[k])), ns, ns)
        f.write('/load/pose', 'geometry_msgs/msg/PoseStamped',
                serialize_message(pose(t[k], load[k])), ns, ns)
        if k % 20 == 0:
            f.write('/setpoint', 'trajectory_msgs/msg/MultiDOFJointTrajectory',
                    serialize_message(make_setpoint('world', t[k], vehicle[k], np.zeros(3),
                                                    np.zeros(3), t[k] - t0)), ns, ns)
        if k % 1000 == 0:
            f.write('/status', 'std_msgs/msg/String',
                    serialize_message(String(data=json.dumps({'state': 'flying'}))), ns, ns)
    f.close()
    return {'poses': 2 * n, 'setpoints': n // 20, 'bytes': path.stat().st_size}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--out', type=Path, default=Path('out/bench/long_log.mcap'))
    args = parser.parse_args()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.out.exists():
        args.out.unlink()
    info = write(args.out, args.minutes)
    from swingfree_core.evaluation.compare import compare_flight
    from swingfree_core.logs.reader import read_flight_log
    times = []
    for _ in range(3):
        t = time.perf_counter()
        compare_flight(read_flight_log(args.out, setpoints=False))
        times.append(time.perf_counter() - t)
    print(json.dumps({**info, 'compare_s_median': round(float(np.median(times)), 2),
                      'compare_s_all': [round(x, 2) for x in times]}))


if __name__ == '__main__':
    main()
