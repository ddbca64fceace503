"""``sim_vehicle``: a simulated quadrotor with its load, seen by a Vicon-style mocap.

Stands in for the hardware: tracks ``setpoint`` like an autopilot in offboard mode, and
publishes ``vehicle/pose`` and ``load/pose`` (geometry_msgs/PoseStamped, sensor-data QoS) with
optional noise, latency and dropouts. Disturbances at run time: ``disturbance/knock`` pushes
the load, ``disturbance/wind`` sets a steady force on it (both geometry_msgs/Vector3),
``disturbance/mocap_outage`` (std_msgs/Float64, seconds) stops the poses for that long while
the vehicle flies on. The physics is ``swingfree_core.dynamics.vehicle``, the mocap
``swingfree_core.dynamics.mocap``.
"""

from __future__ import annotations

import sys
import threading

import numpy as np
from geometry_msgs.msg import PoseStamped, Vector3
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64
from trajectory_msgs.msg import MultiDOFJointTrajectory

from swingfree_core.dynamics.mocap import MocapChannel
from swingfree_core.dynamics.state import LoadParams
from swingfree_core.dynamics.vehicle import TrackingGains, TrackingVehicle
from swingfree_core.errors import SwingfreeError
from swingfree_core.flight.node_parameters import SIM_VEHICLE_PARAMETERS
from swingfree_core.logs.cdr_encode import PoseStampedEncoder
from swingfree_core.plants.mujoco_vehicle import MujocoVehicle
from swingfree_core.plants.quadrotor import vehicle_params

from .conversions import setpoint_fields
from .params import declare_parameters
from .runner import run_node
from .stream import FixedRateLoop, log_scheduling

__all__ = ['SimVehicleNode', 'main']

PARAMETERS = SIM_VEHICLE_PARAMETERS


MAX_OUTAGE = 60.0  # [s]


class SimVehicleNode(Node):
    """The ``swingfree_sim_vehicle`` node."""

    def __init__(self, **kwargs) -> None:
        super().__init__('swingfree_sim_vehicle', **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.frame_id = p['frame_id']
        load = LoadParams(cable_length=p['cable_length'])
        if p['physics'] == 'mujoco':
            self.vehicle = MujocoVehicle(p['initial_position'], p['initial_swing'], load,
                                         vehicle_params(p['vehicle_mass'], p['load_mass']))
        else:
            gains = TrackingGains(kp=p['kp'], kd=p['kd'], lag=p['lag'],
                                  max_accel=p['max_accel'])
            self.vehicle = TrackingVehicle(p['initial_position'], p['initial_swing'], load,
                                           gains)
        self.mocap = MocapChannel(p['noise_std'], p['latency'], p['dropout'], p['seed'])
        self.vehicle_pub = self.create_publisher(PoseStamped, 'vehicle/pose',
                                                 qos_profile_sensor_data)
        self.load_pub = self.create_publisher(PoseStamped, 'load/pose', qos_profile_sensor_data)
        self.pose_cdr = PoseStampedEncoder(self.frame_id)
        self.create_subscription(MultiDOFJointTrajectory, 'setpoint', self._on_setpoint, 10)
        self.create_subscription(Vector3, 'disturbance/knock', self._on_knock, 10)
        self.create_subscription(Vector3, 'disturbance/wind', self._on_wind, 10)
        self.create_subscription(Float64, 'disturbance/mocap_outage', self._on_outage, 10)
        self.wind = np.asarray(p['wind'], float)
        self.gust_amplitude = float(p['gust'])
        self.gust = np.zeros(3)
        self.rng = np.random.default_rng(p['seed'] + 1)
        self.vehicle.load_force = self.wind.copy()
        self.lock = threading.Lock()  # setpoints arrive on the executor, ticks on the loop
        self.published = 0  # pose pairs
        self.started = self.last_time = self.now()
        # Physics and mocap on a fixed-rate thread of their own: an executor timer at 1000 Hz
        # costs more in rclpy's executor than in the simulation itself.
        self.loop = FixedRateLoop(1.0 / p['mocap_rate_hz'], self._on_tick, 'mocap',
                                  p['thread_priority'])
        self.loop.start()
        log_scheduling(self.loop, self.get_logger(), 'physics and mocap loop')
        self.get_logger().info(f"simulated vehicle ({p['physics']} physics) at "
                               f"{p['initial_position']}, cable {p['cable_length']} m, mocap "
                               f"{p['mocap_rate_hz']} Hz")

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_setpoint(self, msg: MultiDOFJointTrajectory) -> None:
        if msg.header.frame_id != self.frame_id or not msg.points:
            self.get_logger().warn(f"setpoint in frame '{msg.header.frame_id}' ignored",
                                   throttle_duration_sec=2.0)
            return
        _, position, velocity, acceleration, _ = setpoint_fields(msg)
        if np.all(np.isfinite(np.concatenate([position, velocity, acceleration]))):
            with self.lock:
                self.vehicle.command(position, velocity, acceleration)

    def _disturbance(self, msg: Vector3, what: str, limit: float) -> np.ndarray | None:
        value = np.array([msg.x, msg.y, msg.z], float)
        if not np.all(np.isfinite(value)) or np.max(np.abs(value)) > limit:
            self.get_logger().warn(f'{what} {value.tolist()} ignored: each component must be '
                                   f'finite and within +-{limit:g}')
            return None
        return value

    def _on_knock(self, msg: Vector3) -> None:
        """Push the load: add this velocity [m/s, frame_id] to it, across the cable."""
        dv = self._disturbance(msg, 'knock', 10.0)
        if dv is not None:
            with self.lock:
                self.vehicle.push(dv)
            self.get_logger().info(f'knock: load pushed by {dv.round(3).tolist()} m/s')

    def _on_wind(self, msg: Vector3) -> None:
        """Steady force on the load per unit mass [m/s^2, frame_id] from now on."""
        wind = self._disturbance(msg, 'wind', 20.0)
        if wind is not None:
            with self.lock:
                self.wind = wind
            self.get_logger().info(f'wind: {wind.round(3).tolist()} m/s^2 on the load')

    def _on_outage(self, msg: Float64) -> None:
        """No poses for ``msg.data`` seconds from now; the physics goes on."""
        seconds = float(msg.data)
        if not 0.0 <= seconds <= MAX_OUTAGE:
            self.get_logger().warn(f'mocap outage of {seconds} s ignored: it must be within '
                                   f'0 to {MAX_OUTAGE:g} s')
            return
        with self.lock:
            self.mocap.outage(self.now(), seconds)
        self.get_logger().info(f'mocap outage: no poses for {seconds:g} s')

    def _on_tick(self) -> None:
        now = self.now()
        with self.lock:
            dt = now - self.last_time
            if self.gust_amplitude > 0.0:  # filtered noise, correlation time about 0.3 s
                self.gust += min(dt / 0.3, 1.0) * (-self.gust + self.gust_amplitude * 2.5
                                                   * self.rng.normal(0.0, 1.0, 3))
            self.vehicle.load_force = self.wind + self.gust * np.array([1.0, 1.0, 0.0])
            self.vehicle.advance(dt)
            self.last_time = now
            self.mocap.capture(now, self.vehicle.vehicle_position, self.vehicle.load_position)
            # A real mocap sees the vehicle's attitude too (the point plant has none).
            attitude = getattr(self.vehicle, 'attitude', None)
        for stamp, vehicle, load in self.mocap.deliver(now):
            # As CDR bytes: 41 us a pair against 135 for messages (bench/tick_messages.py).
            self.vehicle_pub.publish(self.pose_cdr.encode(stamp, vehicle, attitude))
            self.load_pub.publish(self.pose_cdr.encode(stamp, load))
            self.published += 1

    def destroy_node(self) -> None:
        self.loop.stop()
        self.get_logger().info(f'mocap: {self.published} pose pairs published in '
                               f'{self.now() - self.started:.1f} s; {self.loop.ticks} ticks, '
                               f'{self.loop.missed} missed')
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(SimVehicleNode, 'sim_vehicle', args, fatal=(SwingfreeError,))


if __name__ == '__main__':
    sys.exit(main())
