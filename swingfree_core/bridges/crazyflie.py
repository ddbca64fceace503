"""Crazyflie full-state setpoints (Crazyswarm2 ``crazyflie_interfaces/msg/FullState`` on
``cmd_full_state``) from one of our setpoints.

Crazyswarm2's conventions (``crazyflie_py``'s ``cmdFullState``, the firmware's full-state
packet):

- the world frame is the motion-capture frame, z up: ours, so no axes change;
- ``pose.position`` [m], ``twist.linear`` velocity [m/s], ``acc`` [m/s^2] (kinematic, no
  gravity), ``pose.orientation`` a unit quaternion of the yaw, ``twist.angular`` body rates
  [rad/s];
- the radio packet carries millimetres (and mm/s, mm/s^2, mrad/s) as int16, so every value
  must lie within +-32.767 of its unit: a setpoint outside is refused, not wrapped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import SwingfreeError
from .frames import finite_vector, yaw_quaternion

__all__ = ['FullStateFields', 'full_state', 'PACKET_LIMIT']

# int16 of milli-units: the largest magnitude the full-state radio packet can carry.
PACKET_LIMIT = 32.767


@dataclass(frozen=True)
class FullStateFields:
    """The fields of ``crazyflie_interfaces/msg/FullState`` (world frame, z up, SI units)."""

    stamp: float
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]  # x, y, z, w
    velocity: tuple[float, float, float]
    angular_velocity: tuple[float, float, float]
    acceleration: tuple[float, float, float]


def _packable(name: str, value) -> tuple[float, float, float]:
    v = finite_vector(name, value)
    if max(abs(v[0]), abs(v[1]), abs(v[2])) > PACKET_LIMIT:
        raise SwingfreeError(f'setpoint {name} {[round(c, 3) for c in v]} exceeds the '
                             f'Crazyflie full-state range of +-{PACKET_LIMIT} per axis')
    return v


def full_state(position, velocity, acceleration, stamp: float,
               yaw: float = 0.0) -> FullStateFields:
    """The Crazyflie full state for a world-frame setpoint.

    Parameters
    ----------
    position, velocity, acceleration : (3,) world frame [m, m/s, m/s^2]
    stamp : time of the setpoint [s] (the header stamp)
    yaw : heading [rad] from the world x axis, counterclockwise; the body rates are zero (our
        plans hold the heading and carry no jerk to derive them from)
    """
    if not math.isfinite(yaw):
        raise SwingfreeError(f'a Crazyflie full state needs a finite yaw, got {yaw}')
    return FullStateFields(stamp=float(stamp), position=_packable('position', position),
                           orientation=yaw_quaternion(yaw),
                           velocity=_packable('velocity', velocity),
                           angular_velocity=(0.0, 0.0, 0.0),
                           acceleration=_packable('acceleration', acceleration))
