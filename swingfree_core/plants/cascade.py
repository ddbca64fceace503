"""A cascaded multicopter controller in the style of PX4's: position, velocity, attitude,
body rates, then the motors.

- position (P): ``v_sp = v_ff + kp_pos (p_sp - p)``;
- velocity (PID, with the setpoint's acceleration as feed-forward):
  ``a_sp = a_ff + kp_vel e_v + ki_vel int(e_v) + kd_vel d(e_v)/dt``, horizontal and
  vertical gains apart, the integral limited;
- thrust vector: ``f = m (a_sp + g z)`` with the mass of vehicle and load (what PX4's hover
  thrust estimate learns), tilt limited to ``max_tilt``; the body z axis follows it at a
  fixed heading;
- attitude (P on the rotation error, Lee et al.'s geometric form): a body-rate setpoint;
- rates (P with gyroscopic compensation): a body torque;
- mixing: the four rotor thrusts that give the collective thrust and torque, clipped to
  their limits; when a limit cuts in, yaw torque goes first.

Units: SI, world ENU, body FLU. Gains are for the default vehicle of :mod:`.quadrotor`;
their step responses are measured in ``test/test_mujoco_plant.py`` and listed in the README.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .quadrotor import QuadrotorParams, rotor_layout

__all__ = ['CascadeGains', 'CascadeController']

GRAVITY = 9.81


@dataclass(frozen=True)
class CascadeGains:
    """Loop gains [1/s, 1/s^2 for the integrals]; limits in SI units."""

    kp_pos_xy: float = 1.8
    kp_pos_z: float = 2.5
    kp_vel_xy: float = 4.0
    ki_vel_xy: float = 1.0
    kd_vel_xy: float = 0.1
    kp_vel_z: float = 6.0
    ki_vel_z: float = 2.0
    kd_vel_z: float = 0.0
    integral_limit: float = 2.0      # m/s^2 of correction at most
    max_tilt_deg: float = 35.0
    kp_att: float = 9.0              # rotation error to body rate
    kp_rate: float = 28.0            # rate error to angular acceleration
    max_rate: float = 6.0            # rad/s, each body axis
    kp_yaw_att: float = 3.0


class CascadeController:
    """State in, four rotor thrust commands out: :meth:`acceleration_setpoint` and
    :meth:`thrust_vector` at the position loop's rate, :meth:`rotor_thrusts` every physics
    step."""

    def __init__(self, params: QuadrotorParams, gains: CascadeGains = CascadeGains(),
                 yaw: float = 0.0) -> None:
        self.params, self.gains, self.yaw = params, gains, float(yaw)
        self.integral = np.zeros(3)
        self._previous_error: np.ndarray | None = None
        layout = rotor_layout(params)
        k = params.torque_coefficient
        # Rows: collective thrust, torque about x (y * f), about y (-x * f), about z.
        self.mix = np.array([[1.0] * 4, [ry for _, ry, _ in layout],
                             [-rx for rx, _, _ in layout], [-s * k for _, _, s in layout]])
        self.unmix_rows = [tuple(float(x) for x in row) for row in np.linalg.inv(self.mix)]
        self.inertia_tuple = tuple(float(j) for j in params.inertia)

    def acceleration_setpoint(self, p, v, p_sp, v_sp, a_sp, dt: float) -> np.ndarray:
        """Position and velocity loops: the acceleration to fly [m/s^2], world frame."""
        g = self.gains
        kp_pos = np.array([g.kp_pos_xy, g.kp_pos_xy, g.kp_pos_z])
        error = v_sp + kp_pos * (p_sp - p) - v
        d_error = np.zeros(3) if self._previous_error is None or dt <= 0 else \
            (error - self._previous_error) / dt
        self._previous_error = error
        kp = np.array([g.kp_vel_xy, g.kp_vel_xy, g.kp_vel_z])
        ki = np.array([g.ki_vel_xy, g.ki_vel_xy, g.ki_vel_z])
        kd = np.array([g.kd_vel_xy, g.kd_vel_xy, g.kd_vel_z])
        self.integral = np.clip(self.integral + ki * error * dt, -g.integral_limit,
                                g.integral_limit)
        return a_sp + kp * error + self.integral + kd * d_error

    def thrust_vector(self, acceleration) -> np.ndarray:
        """Force the rotors must produce [N], world frame, tilt limited."""
        f = self.params.total_mass * (np.asarray(acceleration, float) + [0.0, 0.0, GRAVITY])
        f[2] = max(f[2], 0.1 * self.params.total_mass * GRAVITY)
        horizontal = math.hypot(f[0], f[1])
        limit = f[2] * math.tan(math.radians(self.gains.max_tilt_deg))
        if horizontal > limit:
            f[:2] *= limit / horizontal
        return f

    def rotor_thrusts(self, f_world, rotation, omega) -> list[float]:
        """Attitude and rate loops and the mixer: four thrusts [N].

        rotation: body to world, a row-major 3x3 sequence; omega: body rates [rad/s]. Plain
        floats, not numpy: at 500 Hz the per-call overhead of small arrays would dominate.
        """
        g = self.gains
        fx, fy, fz = (float(c) for c in f_world)
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        zx, zy, zz = fx / norm, fy / norm, fz / norm
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        # y_d = z_d x x_c with x_c = (cos yaw, sin yaw, 0); x_d = y_d x z_d.
        yx, yy, yz = -zz * sy, zz * cy, zx * sy - zy * cy
        n = math.sqrt(yx * yx + yy * yy + yz * yz)
        yx, yy, yz = yx / n, yy / n, yz / n
        xx, xy, xz = yy * zz - yz * zy, yz * zx - yx * zz, yx * zy - yy * zx
        rd = ((xx, yx, zx), (xy, yy, zy), (xz, yz, zz))
        r = rotation
        # e = R_d^T R - R^T R_d; only the three off-diagonal entries of the vee are needed.
        def m(a, b, i, j):  # (A^T B)[i][j]
            return a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j]
        ex = 0.5 * (m(rd, r, 2, 1) - m(r, rd, 2, 1))
        ey = 0.5 * (m(rd, r, 0, 2) - m(r, rd, 0, 2))
        ez = 0.5 * (m(rd, r, 1, 0) - m(r, rd, 1, 0))
        lim = g.max_rate
        rates = (max(-lim, min(lim, -g.kp_att * ex)), max(-lim, min(lim, -g.kp_att * ey)),
                 max(-lim, min(lim, -g.kp_yaw_att * ez)))
        jx, jy, jz = self.inertia_tuple
        wx, wy, wz = (float(c) for c in omega)
        tx = jx * g.kp_rate * (rates[0] - wx) + (wy * jz * wz - wz * jy * wy)
        ty = jy * g.kp_rate * (rates[1] - wy) + (wz * jx * wx - wx * jz * wz)
        tz = jz * g.kp_rate * (rates[2] - wz) + (wx * jy * wy - wy * jx * wx)
        collective = norm * (r[0][2] * zx + r[1][2] * zy + r[2][2] * zz)
        limit = self.params.max_rotor_thrust
        thrusts = self._unmix(collective, tx, ty, tz)
        if min(thrusts) < 0.0 or max(thrusts) > limit:  # yaw goes first
            thrusts = self._unmix(collective, tx, ty, 0.0)
        return [max(0.0, min(limit, t)) for t in thrusts]

    def _unmix(self, f, tx, ty, tz) -> list[float]:
        return [a * f + b * tx + c * ty + d * tz for a, b, c, d in self.unmix_rows]
