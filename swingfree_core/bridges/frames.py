"""World-frame conventions: ours is ENU (x east, y north, z up), PX4's local frame is NED.

ENU to NED swaps x and y and negates z; it is its own inverse. A yaw in ENU is measured from
east, counterclockwise seen from above; in NED from north, clockwise seen from above (REP 103
and PX4's frame conventions), so ``yaw_ned = pi/2 - yaw_enu``, wrapped into [-pi, pi).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SwingfreeError

__all__ = ['enu_to_ned', 'ned_to_enu', 'yaw_enu_to_ned', 'yaw_ned_to_enu', 'wrap_angle',
           'yaw_quaternion', 'finite_vector']


def finite_vector(name: str, value) -> tuple[float, float, float]:
    """``value`` as 3 finite floats, or :class:`SwingfreeError` naming the setpoint field.
    Plain floats: this runs for every setpoint a bridge forwards."""
    try:
        x, y, z = (float(c) for c in value)
    except (TypeError, ValueError):
        x = y = z = math.nan
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise SwingfreeError(f'setpoint {name} must be 3 finite numbers, got {value!r}')
    return x, y, z


def enu_to_ned(v) -> np.ndarray:
    """A position, velocity or acceleration (3,) in ENU as NED (same unit)."""
    x, y, z = np.asarray(v, float)
    return np.array([y, x, -z])


ned_to_enu = enu_to_ned  # the swap is an involution


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] in [-pi, pi); NaN stays NaN."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi if math.isfinite(angle) else angle


def yaw_enu_to_ned(yaw_enu: float) -> float:
    """Heading [rad]: from east counterclockwise (ENU) to from north clockwise (NED)."""
    return wrap_angle(math.pi / 2.0 - yaw_enu)


yaw_ned_to_enu = yaw_enu_to_ned  # also an involution


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` [rad] about the world z axis."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)
