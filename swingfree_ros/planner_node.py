"""``planner_node``: serves ``plan_to_waypoint`` and streams 50 Hz setpoints.

Glue only: messages become numpy arrays here, every decision is made by ``swingfree_core``
(estimation, flight planning, the flight state machine), and the results go back out as
messages. Interface: see the README's table.
"""

from __future__ import annotations

import math
import struct
import sys
import threading

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory

from swingfree_core import __version__
from swingfree_core.dynamics.estimation import MocapStateEstimator
from swingfree_core.dynamics.mocap_clock import MocapClock
from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import STATE_DIM, LoadParams, P, V
from swingfree_core.errors import ConfigError, SwingfreeError
from swingfree_core.flight.events import FlightState, StatusEvent
from swingfree_core.flight.geofence import Geofence, PlanningError, check_finite
from swingfree_core.flight.health import PlannerHealth
from swingfree_core.flight.node_parameters import PLANNER_PARAMETERS
from swingfree_core.flight.plan import Setpoint, check_cable, plan_flight, predict
from swingfree_core.flight.step_limit import StepLimit
from swingfree_core.flight.supervisor import FlightSupervisor
from swingfree_core.flight.swing_feedback import SwingFeedback
from swingfree_core.logs.cdr import decode_pose_stamped
from swingfree_core.logs.cdr_encode import SetpointEncoder, SwingEstimateEncoder
from swingfree_core.logs.messages import stamp_nanoseconds
from swingfree_core.planning.actions import ActionGrid
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file

from .conversions import SETPOINT_JOINT, EncodedPublisher, make_path, pose_position
from .diagnostics import DIAGNOSTICS_TOPIC, DiagnosticsPublisher
from .flight_recorder import FlightRecorder
from .flight_view import FlightView
from .params import declare_parameters, resolve_psi_file
from .pose_intake import PoseIntake
from .runner import UnexpectedErrors, run_node
from .stream import FixedRateLoop, log_scheduling

__all__ = ['PlannerNode', 'main']

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
POSE_TYPE = 'geometry_msgs/msg/PoseStamped'
STATUS_QOS = QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)

PARAMETERS = PLANNER_PARAMETERS


class PlannerNode(Node):
    """The ``swingfree_planner`` node."""

    def __init__(self, **kwargs) -> None:
        super().__init__('swingfree_planner', **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.frame_id = p['frame_id']
        self.rate_hz = float(p['rate_hz'])
        self.max_duration = float(p['max_duration'])
        self.arrival_radius = float(p['arrival_radius'])
        self.mocap_timeout = float(p['mocap_timeout'])
        self.log_after_arrival = float(p['log_after_arrival'])
        self.replan_lead = float(p['replan_lead'])
        self.step_limit = StepLimit(float(p['max_setpoint_speed']), 1.0 / self.rate_hz)
        self.load = LoadParams(cable_length=float(p['cable_length']))
        self.cable_tolerance = float(p['cable_tolerance'])
        try:
            self.geofence = Geofence(tuple(p['geofence_min']), tuple(p['geofence_max']))
        except ConfigError as exc:
            raise ConfigError(f'parameters geofence_min, geofence_max: {exc}') from None
        try:
            grid = ActionGrid(step=p['action_step'])
        except ConfigError as exc:
            raise ConfigError(f"parameter 'action_step': {exc}") from None
        psi_file = resolve_psi_file(p['psi_file'])
        # A bad parameter, file or trial raises SwingfreeError: main() says so in one line.
        self.value = load_psi_file(psi_file, p['psi_trial'])
        self.planner = GreedyPlanner(self.value, grid,
                                     make_planning_model(p['planning_model'], self.load,
                                                         tau=1.0 / self.rate_hz),
                                     max_swing_deg=p['max_swing_deg'],
                                     goal_horizon_m=p['goal_horizon'],
                                     settle_s=p['settle_s'],
                                     min_time_s=p['min_time_s'])
        warm_up_s = self.planner.warm_up()  # the first plan must not wait for a compiler
        self.estimator = MocapStateEstimator(
            window=p['velocity_window'],
            clock=MocapClock(future_tolerance=p['mocap_future_tolerance'],
                             resync_after=p['mocap_resync_after']))
        self.execution = p['execution']
        self.supervisor = FlightSupervisor(self.execution)
        # The swing filter takes every pose the estimator accepts, on the node's clock.
        self.feedback = SwingFeedback(self.planner, self.geofence,
                                      self.execution == 'closed_loop', p['swing_limit'],
                                      self.cable_tolerance, p['mocap_noise_std'],
                                      self.step_limit.max_speed, p['swing_feedback_gain'])
        self.lock = threading.Lock()
        # Poses taken, and refused: in a wrong frame, outside the geofence.
        self.poses_received = self.rejected_frames = self.rejected_bounds = 0
        self.mocap_margin = float(p['mocap_margin'])
        self._last_setpoint: Setpoint | None = None
        self._last_tick = 0.0  # node time of the last setpoint sent [s]
        self.unexpected = UnexpectedErrors(self.get_logger())
        self.view = FlightView(self.frame_id)

        self.recorder = FlightRecorder(
            p['log_dir'], metadata={'psi': self.value.psi.tolist(), 'psi_file': psi_file,
                                    'parameters': p, 'cable_length': self.load.cable_length,
                                    'version': __version__},
            logger=self.get_logger())

        # Poses bypass the executor (see pose_intake): at mocap rates it would cost more than
        # half a core and slow the setpoint stream.
        self.intake = PoseIntake(
            self, PoseStamped, {'vehicle': 'vehicle/pose', 'load': 'load/pose'},
            qos_profile_sensor_data, self._on_pose, on_error=self._on_intake_error)
        self.path_pub = self.create_publisher(Path, 'planned_path', LATCHED)
        self.load_path_pub = self.create_publisher(Path, 'predicted_load_path', LATCHED)
        self.status_pub = self.create_publisher(String, 'status', STATUS_QOS)
        self.setpoint_out = EncodedPublisher(  # each tick: CDR bytes from a layout made once
            self, MultiDOFJointTrajectory, 'setpoint',
            SetpointEncoder(self.frame_id, SETPOINT_JOINT), self.recorder)
        self.estimate_out = EncodedPublisher(self, JointState, 'swing/estimate',
                                             SwingEstimateEncoder(self.frame_id), self.recorder)
        self.create_service(GetPlan, 'plan_to_waypoint', self._on_plan_request)
        self.diagnostics = DiagnosticsPublisher(self, PlannerHealth(self.mocap_timeout))
        # Logs carry the resolved names, as `ros2 bag record` writes them ('/quad1/setpoint').
        self.topics = {'vehicle/pose': self.intake.topic_names['vehicle'],
                       'load/pose': self.intake.topic_names['load'],
                       'setpoint': self.setpoint_out.topic,
                       'planned_path': self.path_pub.topic_name,
                       'predicted_load_path': self.load_path_pub.topic_name,
                       'status': self.status_pub.topic_name,
                       'swing/estimate': self.estimate_out.topic,
                       'markers': self.view.start(self, p['marker_rate_hz'], self.recorder)}
        self.create_timer(1.0, self._on_heartbeat)
        # The stream has its own thread with absolute deadlines (SCHED_FIFO where permitted):
        # a plan computed in the service callback cannot hold it back, nor can other programs.
        self.stream = FixedRateLoop(1.0 / self.rate_hz, self._on_tick, 'setpoint-stream',
                                    p['thread_priority'])
        self.stream.start()
        log_scheduling(self.stream, self.get_logger(), 'setpoint stream')
        self.intake.start()
        if self.recorder.error:
            self._publish_status(StatusEvent(FlightState.IDLE, 0, 'flight logging disabled: '
                                             f'{self.recorder.error}', self.now()))
        self.get_logger().info(
            f'planning with {self.value.source}, psi={self.value.psi.round(1).tolist()}, '
            f'{self.planner.grid.size} actions, {self.rate_hz:g} Hz, frame {self.frame_id} '
            f'(solvers ready in {warm_up_s:.1f} s)')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # Mocap ------------------------------------------------------------------------------
    def _on_pose(self, data: bytes, body: str) -> None:
        # Poses arrive serialized: decoding the three numbers we need and logging
        # the bytes as they came costs far less than building and re-serializing messages.
        try:
            stamp, position, frame = decode_pose_stamped(data)
        except (ValueError, IndexError, struct.error):
            self.get_logger().warn(f'{body} pose could not be decoded: ignored',
                                   throttle_duration_sec=2.0)
            return
        if frame != self.frame_id:
            self.rejected_frames += 1
            self.get_logger().warn(f"{body} pose in frame '{frame}', expected "
                                   f"'{self.frame_id}': ignored", throttle_duration_sec=2.0)
            return
        if np.all(np.isfinite(position)) and not self.geofence.contains(position,
                                                                           self.mocap_margin):
            self.rejected_bounds += 1
            self.get_logger().warn(f'{body} pose at {np.round(position, 3).tolist()} is more '
                                   f'than mocap_margin {self.mocap_margin:g} m outside the '
                                   'geofence: ignored', throttle_duration_sec=2.0)
            return
        now = self.now()
        with self.lock:
            verdict = (self.estimator.add_vehicle if body == 'vehicle'
                       else self.estimator.add_load)(stamp, position, now=now)
            if verdict and body == 'vehicle':
                self.supervisor.set_hold_if_unset(position)
            if verdict:
                self.feedback.add_pose(body == 'vehicle', verdict.time, position)
                setattr(self.view, body, position)
        if verdict.resynced:
            self._report(f'mocap clock re-anchored after {verdict.reason} stamps: offset '
                         f'{self.estimator.clock.offset:+.3f} s (node minus mocap)', now)
        elif not verdict:
            self.get_logger().warn(
                f'{body} pose refused ({verdict.reason}): stamp {stamp:.3f} s, node clock '
                f'{now:.3f} s', throttle_duration_sec=2.0)
        if verdict:
            self.poses_received += 1
            self.recorder.write_serialized(self.topics[f'{body}/pose'], POSE_TYPE, data, stamp)

    def _report(self, reason: str, now: float) -> None:
        """Log and publish a status line that changes no state."""
        self.get_logger().warn(reason)
        with self.lock:
            event = self.supervisor.status(now, reason, notice=True)
        self._publish_status(event)

    def _on_intake_error(self, exc: BaseException) -> None:
        self.get_logger().error(f'mocap pose handling failed: {exc!r}',
                                throttle_duration_sec=2.0)

    # Setpoint stream ----------------------------------------------------------------------
    def _on_tick(self) -> None:
        now = self.now()
        notes: list[str] = []
        swing = None
        try:
            with self.lock:
                reference = self.supervisor.setpoint(now)
                result = self.feedback.tick(now, reference, self.estimator.age(now) <=
                                            self.mocap_timeout, self.estimator.cable_distance(),
                                            self._last_setpoint)
                sp, swing, notes = result.setpoint, result.swing, result.notes
                if result.abort is not None:  # hold where the last setpoint was
                    self.get_logger().error(f'closed loop: {result.abort}')
                    last = self._last_setpoint or reference
                    self.supervisor.abort(now, result.abort, last.position)
                    sp = self.supervisor.setpoint(now)
                events = self.supervisor.pop_events()
        except Exception as exc:  # noqa: BLE001 - the stream must go on whatever happens
            self.unexpected.log('the setpoint stream', exc)
            sp, events = self._last_setpoint, []
            if sp is not None:  # hold where the last good setpoint was, at rest
                sp = Setpoint(sp.position, np.zeros(3), np.zeros(3), sp.time_from_start)
        if sp is not None:
            sp, limited = self.step_limit.apply(sp, self._last_setpoint, now - self._last_tick)
            self._last_tick = now
            if limited:
                self.get_logger().error(
                    f'setpoint step limited to {self.step_limit.max_step:.3f} m '
                    f'(max_setpoint_speed); {self.step_limit.limited} ticks so far',
                    throttle_duration_sec=2.0)
            self._last_setpoint, self.view.setpoint = sp, sp.position
            self.setpoint_out.send(now, sp.position, sp.velocity, sp.acceleration,
                                   sp.time_from_start)
            with self.lock:
                self.feedback.commanded(now, sp.acceleration)
        if swing is not None:  # the filter's swing, about the wind's equilibrium
            self.estimate_out.send(now, swing)
        for event in events:
            self._publish_status(event)
        for note in notes:
            self._report(note, now)

    def _on_heartbeat(self) -> None:
        self.recorder.poll()
        if (late := self.stream.rate_warning()) is not None:
            self.get_logger().warn(f'setpoint stream: {late}', throttle_duration_sec=10.0)
        with self.lock:
            now = self.now()
            age = self.estimator.age(now)
            status = self.supervisor.status(now, heartbeat=True, details={
                'mocap_age_s': round(age, 4) if math.isfinite(age) else None,
                'logging': self.recorder.error or ('on' if self.recorder.enabled else 'off'),
                'log_stats': self.recorder.stats(), 'poses_received': self.poses_received,
                'mocap_wakes': self.intake.wakes, 'mocap_clock': self.estimator.clock.stats(),
                'poses_refused_frame': self.rejected_frames, 'swing_filter': self.feedback.stats(),
                'poses_refused_bounds': self.rejected_bounds,
                'stream': {**self.stream.stats(), 'steps_limited': self.step_limit.limited}})
        self._publish_status(status)
        self.recorder.write(DIAGNOSTICS_TOPIC, self.diagnostics.report(status.to_dict()), now)

    def _publish_status(self, status: StatusEvent) -> None:
        msg = String(data=status.to_json())
        self.status_pub.publish(msg)
        self.recorder.write(self.topics['status'], msg, self.now())
        if status.heartbeat:
            return
        if status.state == FlightState.ARRIVED:
            self.recorder.finish_flight(status.plan_id, self.log_after_arrival)
        elif status.state == FlightState.ABORTED:
            self.recorder.finish_flight(status.plan_id)

    # Planning -----------------------------------------------------------------------------
    def _on_plan_request(self, request: GetPlan.Request, response: GetPlan.Response):
        now = self.now()
        # The stamp of the goal's header, if the client set one, identifies the request, so
        # that a refusal on `status` can be paired with it.
        request_id = stamp_nanoseconds(request.goal.header.stamp) or None
        try:
            plan, fly, t0, arrival_rule = self._plan(request, now)
        except Exception as exc:  # noqa: BLE001 - no request may stop the node or its stream
            if isinstance(exc, SwingfreeError):
                reason = str(exc)
            else:
                reason = f'internal error: {type(exc).__name__}: {exc}'
                self.unexpected.log('planning', exc)
            self.get_logger().error(f'plan_to_waypoint refused: {reason}')
            with self.lock:
                self.supervisor.refuse(now, reason, request_id)
                events = self.supervisor.pop_events()
            for event in events:
                self._publish_status(event)
            response.plan = Path()
            response.plan.header.frame_id = self.frame_id
            return response
        path = make_path(self.frame_id, t0, plan.tau, plan.states[:, P])
        response.plan = path
        if fly:
            load_positions = plan.load_positions(self.load.cable_length)
            load_path = make_path(self.frame_id, t0, plan.tau, load_positions)
            self.view.set_load_path(load_positions)
            installed = self.now()
            if installed > t0:
                self.get_logger().warn(f'planning took {1e3 * (installed - now):.0f} ms, more '
                                       f'than replan_lead: the switch comes '
                                       f'{1e3 * (installed - t0):.0f} ms late')
            with self.lock:
                plan_id = self.supervisor.start(plan, t0, installed)
                self.feedback.start(plan.goal, t0, plan_id, arrival_rule, plan.reference)
                events = self.supervisor.pop_events()
            self.recorder.start_flight(plan_id, t0, [(self.topics['planned_path'], path), (
                self.topics['predicted_load_path'], load_path)])
            self.path_pub.publish(path)
            self.load_path_pub.publish(load_path)
            for event in events:
                self._publish_status(event)
            self.get_logger().info(f'plan {plan_id}: {plan.describe()}')
        return response

    def _plan(self, request: GetPlan.Request, now: float):
        goal_msg = request.goal
        if goal_msg.header.frame_id != self.frame_id:
            raise PlanningError(f"goal frame '{goal_msg.header.frame_id}' is not "
                                f"'{self.frame_id}'")
        _, goal, _ = pose_position(goal_msg)
        goal = check_finite('goal', goal)
        tolerance = float(request.tolerance)
        if not math.isfinite(tolerance) or tolerance < 0:
            raise PlanningError(f'tolerance must be a finite number >= 0, got {tolerance}')
        arrival = ArrivalRule.for_load(self.load, radius=tolerance or self.arrival_radius)
        if request.start.header.frame_id:
            if request.start.header.frame_id != self.frame_id:
                raise PlanningError(f"start frame '{request.start.header.frame_id}' is not "
                                    f"'{self.frame_id}'")
            start = np.zeros(STATE_DIM)
            start[P] = check_finite('start', pose_position(request.start)[1])
            plan = plan_flight(self.planner, start, goal, self.max_duration, arrival,
                               self.geofence, self.step_limit.max_speed)
            return plan, False, now, arrival
        # The new plan takes over `replan_lead` from now, from where the vehicle is then
        # commanded to be (flying or holding); the current plan (or hold) runs until then, so
        # no setpoint jumps, and a bogus vehicle pose cannot move the start. Mocap gives the
        # swing.
        t_start = now + self.replan_lead
        tau = self.planner.model.tau
        with self.lock:
            measured = self.estimator.state(now, self.mocap_timeout)
            swing = self.feedback.swing(now)
            if swing is not None:
                measured[6:10] = swing
            distance = self.estimator.cable_distance()
            commanded = self.supervisor.peek(t_start)
            accelerations = self.supervisor.accelerations(now, t_start, tau)
            flying = self.feedback.predicted_start(now, t_start, measured[6:10])
        check_cable(distance, self.load.cable_length, self.cable_tolerance)
        start = predict(self.planner.model, measured, accelerations)
        if flying is not None:  # the closed loop flies: its own reference, ahead
            start = flying
        elif commanded is not None:
            start[P], start[V] = commanded.position, commanded.velocity
        plan = plan_flight(self.planner, start, goal, self.max_duration, arrival, self.geofence,
                           self.step_limit.max_speed)
        return plan, True, t_start, arrival

    def destroy_node(self) -> None:
        self.intake.stop()
        self.stream.stop()
        self.recorder.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(PlannerNode, 'planner_node', args, fatal=(SwingfreeError,))


if __name__ == '__main__':
    sys.exit(main())
