"""``mission``: fly a list of waypoints through ``plan_to_waypoint``, one after the other.

The example to copy for a mission script of your own::

    mission --waypoints params/mission_9.yaml [--hold 3.0] [--json]

For each waypoint it calls the service, waits for ``arrived`` on ``status``, watches the load
for ``--hold`` seconds, and prints one line: flight time, final distance (measured by mocap)
and residual swing (the largest swing while holding).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Vector3
from nav_msgs.srv import GetPlan
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import String

from swingfree_core.cli_args import number_arg
from swingfree_core.dynamics.state import angles_swing_deg, swing_angles_from_positions
from swingfree_core.errors import SwingfreeError
from swingfree_core.logs.messages import stamp_nanoseconds
from swingfree_core.yaml_io import load_yaml

from .conversions import pose_position, stamp_seconds
from .planner_node import STATUS_QOS
from .runner import spin_until

__all__ = ['MissionClient', 'load_waypoints', 'main']


#: Refusals for want of mocap: none heard yet (DDS discovery is per subscription, so right after
#: start-up the planner may not have heard a body the mission has) or none for longer than
#: mocap_timeout. The mission retries them for PLANNER_READY_TIMEOUT_S [s] before the waypoint
#: counts as failed; the planner moves nothing while it refuses.
WAITING_FOR_MOCAP = ('no vehicle pose received yet', 'no load pose received yet',
                     'mocap is stale')
PLANNER_READY_TIMEOUT_S = 10.0


def refusal_reason(statuses: list[dict], request_id: int) -> str | None:
    """The reason of the refusal on `status` that carries ``request_id`` (the request's goal
    stamp [ns]), or None while there is none."""
    return next((s['reason'] for s in statuses if s.get('refused')
                 and s.get('request_id') == request_id), None)


def waiting_for_mocap(reason: str) -> bool:
    """Whether a refusal's reason is one the mission retries (see WAITING_FOR_MOCAP)."""
    return any(words in reason for words in WAITING_FOR_MOCAP)


def load_waypoints(path: str | Path) -> tuple[str, np.ndarray]:
    """(frame id, waypoints (n, 3) [m]) of a mission file."""
    doc = load_yaml(path, 'mission file')
    if not isinstance(doc, dict) or 'waypoints' not in doc:
        raise SwingfreeError(f"{path}: expected a mapping with a 'waypoints' list")
    try:
        points = np.asarray(doc['waypoints'], float)
    except (TypeError, ValueError):
        points = np.zeros(0)
    if points.ndim != 2 or points.shape[1:] != (3,) or not len(points) \
            or not np.all(np.isfinite(points)):
        raise SwingfreeError(f'{path}: waypoints must be a non-empty list of finite [x, y, z]')
    return str(doc.get('frame_id', 'world')), points


class MissionClient(Node):
    """Service client plus the status and mocap subscriptions a mission needs."""

    def __init__(self) -> None:
        super().__init__('swingfree_mission')
        self.client = self.create_client(GetPlan, 'plan_to_waypoint')
        self.knock_pub = self.create_publisher(Vector3, 'disturbance/knock', 10)
        self.statuses: list[dict] = []
        self.vehicle = None
        self.load = None
        self.create_subscription(String, 'status', self._on_status, STATUS_QOS)
        self.create_subscription(PoseStamped, 'vehicle/pose', self._on_vehicle,
                                 qos_profile_sensor_data)
        self.create_subscription(PoseStamped, 'load/pose', self._on_load,
                                 qos_profile_sensor_data)

    def _on_status(self, msg: String) -> None:
        self.statuses.append(json.loads(msg.data))

    def _on_vehicle(self, msg: PoseStamped) -> None:
        self.vehicle = pose_position(msg)[1]

    def _on_load(self, msg: PoseStamped) -> None:
        self.load = pose_position(msg)[1]

    def spin_until(self, predicate, timeout: float) -> bool:
        return spin_until(self, predicate, timeout, poll=0.02)

    def swing_deg(self) -> float:
        if self.vehicle is None or self.load is None:
            return float('nan')
        return float(angles_swing_deg(swing_angles_from_positions(self.vehicle, self.load)))

    def fly_to(self, frame_id: str, waypoint: np.ndarray, hold: float, settle: float = 0.0,
               knock=None, timeout: float = 30.0) -> dict:
        """Fly to one waypoint; returns its result line as a dict. The residual swing is
        the largest from ``settle`` to ``hold`` seconds after arrival. ``knock``: a velocity
        [m/s] to push the load with, 2 s into the flight (``disturbance/knock``, which only
        the simulated vehicle obeys)."""
        request = GetPlan.Request()
        request.goal.header.frame_id = frame_id
        request.goal.pose.position.x, request.goal.pose.position.y, \
            request.goal.pose.position.z = (float(v) for v in waypoint)
        request.goal.pose.orientation.w = 1.0
        # The goal's stamp identifies this request: a refusal on `status` carries it back
        # as `request_id`, so an older refusal is never taken for this one's.
        request.goal.header.stamp = self.get_clock().now().to_msg()
        request_id = stamp_nanoseconds(request.goal.header.stamp)
        known = max((s.get('plan_id', 0) for s in self.statuses), default=0)
        t_call = time.monotonic()
        future = self.client.call_async(request)
        if not self.spin_until(future.done, 10.0):
            return {'waypoint': waypoint.tolist(), 'ok': False, 'reason': 'service timeout'}
        path = future.result().plan
        if not path.poses:
            self.spin_until(lambda: refusal_reason(self.statuses, request_id) is not None, 2.0)
            reason = refusal_reason(self.statuses, request_id) or \
                'refused (no status for this request)'
            return {'waypoint': waypoint.tolist(), 'ok': False, 'reason': reason}

        def arrived():
            return any(s['state'] == 'arrived' and s.get('plan_id', 0) > known
                       for s in self.statuses)

        if knock is not None:
            self.spin_until(arrived, 2.0)
            self.knock_pub.publish(Vector3(x=float(knock[0]), y=float(knock[1]),
                                           z=float(knock[2])))

        if not self.spin_until(arrived, timeout):
            return {'waypoint': waypoint.tolist(), 'ok': False, 'reason': 'no arrival'}
        flight_time = time.monotonic() - t_call
        distance = float(np.linalg.norm(self.vehicle - waypoint))
        swings = []
        self.spin_until(lambda: False, settle)
        self.spin_until(lambda: swings.append(self.swing_deg()) and False, hold - settle)
        return {'waypoint': waypoint.tolist(), 'ok': True,
                'planned_duration_s': round(stamp_seconds(path.poses[-1].header.stamp)
                                            - stamp_seconds(path.poses[0].header.stamp), 2),
                'flight_time_s': round(flight_time, 2), 'final_distance_m': round(distance, 4),
                'residual_swing_deg': round(float(np.nanmax(swings)), 3)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='mission', description=__doc__.splitlines()[0])
    parser.add_argument('--waypoints', required=True, type=Path, help='mission file (YAML)')
    parser.add_argument('--hold', type=number_arg(0.0, 600.0), default=3.0,
                        help='seconds to watch the swing after each arrival')
    parser.add_argument('--settle', type=number_arg(0.0, 600.0), default=0.0,
                        help='the residual swing is measured from this long after arrival')
    parser.add_argument('--knock', type=number_arg(1, 10_000, int), default=None, metavar='N',
                        help='simulation only: push the load 0.43 m/s sideways 2 s into the '
                             'flight to waypoint N (1 = the first)')
    parser.add_argument('--json', action='store_true', help='print the results as JSON')
    args, ros_args = parser.parse_known_args(argv)
    if args.settle >= args.hold > 0.0:
        parser.error(f'argument --settle: {args.settle:g} must be less than --hold '
                     f'{args.hold:g}')
    try:
        frame_id, waypoints = load_waypoints(args.waypoints)
    except SwingfreeError as exc:
        print(f'mission: error: {exc}', file=sys.stderr)
        return 2
    rclpy.init(args=ros_args)
    node = MissionClient()
    results = []
    try:
        # A planner node's first start after an install compiles its solvers (about 20 s).
        if not node.client.wait_for_service(timeout_sec=60.0):
            print('mission: error: plan_to_waypoint is not available', file=sys.stderr)
            return 2
        if not node.spin_until(lambda: node.vehicle is not None, 10.0):
            print('mission: error: no vehicle/pose received', file=sys.stderr)
            return 2
        if not args.json:
            print(f"{'#':>2} {'waypoint [m]':>20} {'planned [s]':>11} {'flown [s]':>9} "
                  f"{'distance [m]':>12} {'residual swing [deg]':>20}")
        for k, waypoint in enumerate(waypoints, 1):
            knock = (0.0, 0.43, 0.0) if args.knock == k else None
            if knock is not None and not args.json:
                print(f'   (the load is knocked 2 s into flight {k}: 0.43 m/s across the '
                      'cable, 40 deg/s)', flush=True)
            result = node.fly_to(frame_id, waypoint, args.hold, args.settle, knock)
            deadline = time.monotonic() + PLANNER_READY_TIMEOUT_S
            while (not result['ok'] and waiting_for_mocap(result['reason'])
                   and time.monotonic() < deadline):
                node.spin_until(lambda: False, 0.25)
                result = node.fly_to(frame_id, waypoint, args.hold, args.settle, knock)
            results.append(result)
            if args.json:
                continue
            wp = '(' + ', '.join(f'{v:5.2f}' for v in waypoint) + ')'
            if result['ok']:
                print(f"{k:>2} {wp:>20} {result['planned_duration_s']:>11.2f} "
                      f"{result['flight_time_s']:>9.2f} {result['final_distance_m']:>12.3f} "
                      f"{result['residual_swing_deg']:>20.2f}", flush=True)
            else:
                print(f"{k:>2} {wp:>20} failed: {result['reason']}", flush=True)
        if args.json:
            print(json.dumps(results))
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0 if results and all(r['ok'] for r in results) else 1


if __name__ == '__main__':
    sys.exit(main())
