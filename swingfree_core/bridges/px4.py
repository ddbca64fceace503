"""PX4 offboard setpoints over ROS 2: ``px4_msgs/TrajectorySetpoint`` and
``px4_msgs/OffboardControlMode`` fields from one of our setpoints.

PX4's conventions (``msg/TrajectorySetpoint.msg``, the offboard-mode guide):

- the local world frame is NED, in metres, m/s and m/s^2;
- ``timestamp`` is an unsigned integer in microseconds;
- a NaN field is not controlled; in multicopter position mode a finite position is tracked
  and finite velocity and acceleration are its feed-forward, so all three come from the same
  instant of the plan (kinematically consistent); ``jerk`` is for logging only (NaN here);
- the acceleration setpoint is kinematic: PX4 adds gravity through its hover thrust;
- ``OffboardControlMode`` names the highest-order setpoint that is controlled; with
  ``position`` set, PX4 requires a position estimate and reads ``TrajectorySetpoint``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import SwingfreeError
from .frames import finite_vector, yaw_enu_to_ned

__all__ = ['Px4TrajectorySetpoint', 'trajectory_setpoint', 'offboard_control_mode',
           'microseconds']

NAN3 = (math.nan, math.nan, math.nan)


@dataclass(frozen=True)
class Px4TrajectorySetpoint:
    """The fields of ``px4_msgs/msg/TrajectorySetpoint`` (NED, SI units, microseconds)."""

    timestamp: int
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    acceleration: tuple[float, float, float]
    jerk: tuple[float, float, float]
    yaw: float
    yawspeed: float


def microseconds(t: float) -> int:
    """``t`` seconds as PX4's unsigned microsecond timestamp."""
    if not math.isfinite(t) or t < 0:
        raise SwingfreeError(f'a PX4 timestamp needs a finite time >= 0 s, got {t}')
    return int(round(t * 1e6))


def _vector(name: str, value) -> tuple[float, float, float]:
    """ENU to NED (see :func:`~.frames.enu_to_ned`), on plain floats."""
    x, y, z = finite_vector(name, value)
    return y, x, -z


def trajectory_setpoint(position, velocity, acceleration, stamp: float,
                        yaw_enu: float = math.nan) -> Px4TrajectorySetpoint:
    """The PX4 setpoint for an ENU world-frame setpoint.

    Parameters
    ----------
    position, velocity, acceleration : (3,) ENU [m, m/s, m/s^2], all finite
    stamp : time of the setpoint [s] (the bridge's clock), sent in microseconds
    yaw_enu : heading [rad] from east, counterclockwise; NaN leaves yaw uncontrolled (PX4
        then keeps whatever heading it has), and so does the yaw rate
    """
    yaw = yaw_enu_to_ned(yaw_enu) if math.isfinite(yaw_enu) else math.nan
    return Px4TrajectorySetpoint(
        timestamp=microseconds(stamp), position=_vector('position', position),
        velocity=_vector('velocity', velocity), acceleration=_vector('acceleration',
                                                                     acceleration),
        jerk=NAN3, yaw=yaw, yawspeed=0.0 if math.isfinite(yaw) else math.nan)


def offboard_control_mode(stamp: float) -> dict:
    """The ``px4_msgs/msg/OffboardControlMode`` fields that go with :func:`trajectory_setpoint`:
    position control (velocity and acceleration ride along as feed-forward)."""
    return {'timestamp': microseconds(stamp), 'position': True, 'velocity': False,
            'acceleration': False, 'attitude': False, 'body_rate': False,
            'thrust_and_torque': False, 'direct_actuator': False}
