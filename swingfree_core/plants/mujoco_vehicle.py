"""The MuJoCo quadrotor as a drop-in for :class:`~swingfree_core.dynamics.vehicle.TrackingVehicle`:
the same ``command`` / ``advance`` / ``push`` / ``knock`` / ``load_force`` / positions / ``state``,
plus the vehicle's attitude.

Each physics step (``params.timestep``) runs the cascade (:mod:`.cascade`) on the true state,
applies the load's quadratic drag and the wind force, and steps MuJoCo. ``advance`` carries
the remainder of a duration that is not a whole number of steps over to the next call, so
time is never lost or stretched. World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..dynamics.state import LoadParams, load_offset, swing_angles_from_positions
from .cascade import CascadeController, CascadeGains
from .quadrotor import QuadrotorParams, quadrotor_mjcf

__all__ = ['MujocoVehicle']


def _rotation(quat_wxyz) -> tuple:
    """Body-to-world rotation, rows of floats, of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


class MujocoVehicle:
    """A quadrotor with rotors, a cascaded controller and its load on a slack-capable cable.

    Parameters
    ----------
    position : start of the attachment point [m]; the load hangs still below it (or at
        ``swing`` = (phi, theta) [rad])
    load : its cable_length overrides ``params.cable_length``
    params, gains : vehicle and controller (defaults: :class:`QuadrotorParams`,
        :class:`CascadeGains`)
    fixed_vehicle : weld the vehicle to the world (a pendulum rig for tests)
    """

    def __init__(self, position=(0.0, 0.0, 1.0), swing=(0.0, 0.0),
                 load: LoadParams | None = None, params: QuadrotorParams | None = None,
                 gains: CascadeGains = CascadeGains(), fixed_vehicle: bool = False,
                 position_rate_hz: float = 100.0) -> None:
        import mujoco  # the physics engine is needed only when this plant is used
        self._mj = mujoco
        params = params or QuadrotorParams()
        if load is not None:
            params = replace(params, cable_length=load.cable_length)
        self.params = params
        self.load = LoadParams(cable_length=params.cable_length)
        self.fixed = fixed_vehicle
        self.model = mujoco.MjModel.from_xml_string(quadrotor_mjcf(params, position,
                                                                   fixed_vehicle))
        self.data = mujoco.MjData(self.model)
        self.controller = CascadeController(params, gains)
        # The position and velocity loops run at this rate (PX4 runs them at its estimator's
        # rate); attitude, rates and mixing at every physics step.
        self.position_every = max(1, int(round(1.0 / (position_rate_hz * params.timestep))))
        self._steps = 0
        self._force = np.zeros(3)
        self._attach = self.model.site('attach').id
        self._load_q = 0 if fixed_vehicle else 7   # the load's free joint in qpos
        self._load_v = 0 if fixed_vehicle else 6
        self._load_body = self.model.body('load').id
        self.setpoint: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.load_force = np.zeros(3)  # on the load per unit load mass [m/s^2] (wind)
        self._carry = 0.0
        self.data.act[:] = params.total_mass * 9.81 / 4  # rotors spun up to hover
        self._place_load(np.asarray(position, float), np.asarray(swing, float))
        mujoco.mj_forward(self.model, self.data)

    def _place_load(self, position: np.ndarray, swing: np.ndarray) -> None:
        q = self._load_q
        self.data.qpos[q:q + 3] = position + load_offset(swing, self.params.cable_length)

    def command(self, position, velocity, acceleration) -> None:
        """Track a new setpoint from now on (world frame)."""
        self.setpoint = (np.asarray(position, float), np.asarray(velocity, float),
                         np.asarray(acceleration, float))

    def advance(self, duration: float) -> None:
        """Simulate ``duration`` seconds (whole physics steps; the rest carries over)."""
        if duration <= 0.0:
            return
        dt = self.params.timestep
        self._carry += duration
        steps = int(self._carry / dt + 1e-9)
        self._carry -= steps * dt
        for _ in range(steps):
            self._step(dt)

    def _step(self, dt: float) -> None:
        d = self.data
        if not self.fixed:
            c = self.controller
            if self._steps % self.position_every == 0:
                p, v = d.qpos[0:3], d.qvel[0:3]
                if self.setpoint is None:  # hover where it is until told otherwise
                    self.setpoint = (p.copy(), np.zeros(3), np.zeros(3))
                p_sp, v_sp, a_sp = self.setpoint
                a = c.acceleration_setpoint(p, v, p_sp, v_sp, a_sp, dt * self.position_every)
                self._force = c.thrust_vector(a)
            d.ctrl[:] = c.rotor_thrusts(self._force, _rotation(d.qpos[3:7]), d.qvel[3:6])
        self._steps += 1
        q = self._load_v
        vx, vy, vz = (float(x) for x in d.qvel[q:q + 3])
        drag = self.params.load_drag * (vx * vx + vy * vy + vz * vz) ** 0.5
        m, w = self.params.load_mass, self.load_force
        d.xfrc_applied[self._load_body, :3] = (m * w[0] - drag * vx, m * w[1] - drag * vy,
                                               m * w[2] - drag * vz)
        self._mj.mj_step(self.model, d)

    def push(self, velocity) -> None:
        """A knock on the load: ``velocity`` (3,) [m/s] world frame added to the load's,
        across the cable (the component along a taut cable is taken up by it)."""
        dv = np.asarray(velocity, float)
        r = self.load_position - self.vehicle_position
        n = r / max(float(np.linalg.norm(r)), 1e-9)
        q = self._load_v
        self.data.qvel[q:q + 3] += dv - (dv @ n) * n

    def _swing_jacobian(self) -> np.ndarray:
        """d(load offset)/d(phi, theta) (3, 2) at the current angles."""
        eta = swing_angles_from_positions(self.vehicle_position, self.load_position)
        h, length = 1e-6, self.params.cable_length
        base = load_offset(eta, length)
        return np.stack([(load_offset(eta + [h, 0.0], length) - base) / h,
                         (load_offset(eta + [0.0, h], length) - base) / h], axis=1)

    def knock(self, rate) -> None:
        """Add ``rate`` = (phi_dot, theta_dot) [rad/s] to the load's swing rates at once."""
        q = self._load_v
        self.data.qvel[q:q + 3] += self._swing_jacobian() @ np.asarray(rate, float)

    def set_velocity(self, velocity, swing_rate=(0.0, 0.0)) -> None:
        """Start moving: the vehicle at ``velocity`` [m/s], the load with it plus the swing
        rates (phi_dot, theta_dot) [rad/s]."""
        v = np.asarray(velocity, float)
        if not self.fixed:
            self.data.qvel[0:3] = v
        q = self._load_v
        self.data.qvel[q:q + 3] = v + self._swing_jacobian() @ np.asarray(swing_rate, float)
        self._mj.mj_forward(self.model, self.data)

    @property
    def vehicle_position(self) -> np.ndarray:
        return self.data.site_xpos[self._attach].copy()

    @property
    def load_position(self) -> np.ndarray:
        q = self._load_q
        return self.data.qpos[q:q + 3].copy()

    @property
    def attitude(self) -> np.ndarray:
        """Vehicle orientation (x, y, z, w), body FLU to world ENU."""
        if self.fixed:
            return np.array([0.0, 0.0, 0.0, 1.0])
        w, x, y, z = self.data.qpos[3:7]
        return np.array([x, y, z, w])

    @property
    def cable_slack(self) -> float:
        """How much shorter than the cable the attachment-load distance is [m]."""
        return self.params.cable_length - float(self.data.ten_length[0])

    @property
    def state(self) -> np.ndarray:
        """(p, v, phi, theta, phi_dot, theta_dot) of the vehicle and load, as the point
        plant's state vector (angles from the positions, rates from the velocities)."""
        p, pl = self.vehicle_position, self.load_position
        v = np.zeros(3) if self.fixed else self.data.qvel[0:3].copy()
        vl = self.data.qvel[self._load_v:self._load_v + 3]
        eta = swing_angles_from_positions(p, pl)
        h = 1e-4
        eta_next = swing_angles_from_positions(p + h * v, pl + h * vl)
        return np.concatenate([p, v, eta, (eta_next - eta) / h])
