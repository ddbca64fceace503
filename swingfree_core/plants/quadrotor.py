"""The quadrotor and its load as an MJCF model, generated from parameters.

Defaults: a quadrotor of about 1 kg (a 450 mm frame with a mocap marker set) carrying a
0.15 kg load on 0.62 m of cable. Frames: world ENU (z up); body x forward, y left, z up
(FLU). The model:

- the vehicle, a free body whose origin is the cable attachment point (what mocap tracks);
- four rotors in an X: each a site at ``arm`` from the centre, a thrust actuator along the
  body z axis with a first-order lag (``motor_tau``, MuJoCo's filter dynamics), limited to
  ``[0, max_rotor_thrust]``, and the drag torque ``torque_coefficient * thrust`` about z,
  alternating in sign (rotors 0 and 2 spin counterclockwise seen from above);
- the load, a free sphere;
- the cable, a spatial tendon from the attachment point to the load's centre with a length
  limit: at most ``cable_length``, and shorter freely (slack) when the load is thrown or
  the vehicle drops faster than the load falls. It is massless and inextensible up to the
  limit's constraint softness; a chain of links would add bending and link inertia that a
  light cable does not have, and cost a body per link (``docs/results.md`` compares them).

Drag on the load and wind are applied by the plant (:mod:`.mujoco_vehicle`), not by MuJoCo's
fluid model, so that wind means the same force per unit load mass as on the point plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

__all__ = ['QuadrotorParams', 'quadrotor_mjcf', 'rotor_layout', 'vehicle_params']


@dataclass(frozen=True)
class QuadrotorParams:
    """Vehicle, rotors and load. SI units: kg, m, kg m^2, N, s."""

    mass: float = 1.0                    # vehicle, without the load
    inertia: tuple[float, float, float] = (0.0082, 0.0082, 0.0149)  # about body x, y, z
    arm: float = 0.17                    # centre to each rotor
    max_rotor_thrust: float = 7.0        # per rotor: thrust to weight 2.5 with the load
    torque_coefficient: float = 0.016    # rotor drag torque per newton of thrust [m]
    motor_tau: float = 0.03              # first-order lag of each rotor's thrust
    load_mass: float = 0.15
    load_radius: float = 0.03
    cable_length: float = 0.62           # attachment point to load centre
    load_drag: float = 0.0008            # quadratic drag 1/2 rho Cd A of the load [kg/m]
    timestep: float = 0.002              # physics step (the controller runs every step)

    @property
    def total_mass(self) -> float:
        return self.mass + self.load_mass


def vehicle_params(vehicle_mass: float, load_mass: float,
                   base: QuadrotorParams = QuadrotorParams()) -> QuadrotorParams:
    """``base`` for another vehicle and load mass [kg]: inertia and rotor thrust scale with
    the vehicle's mass (a geometrically similar frame keeps its arm), so thrust to weight
    and the loops' responses stay those of the default."""
    k = vehicle_mass / base.mass
    total = (vehicle_mass + load_mass) / base.total_mass
    ixx, iyy, izz = base.inertia
    return replace(base, mass=vehicle_mass, load_mass=load_mass,
                   inertia=(k * ixx, k * iyy, k * izz),
                   max_rotor_thrust=base.max_rotor_thrust * total)


def rotor_layout(params: QuadrotorParams) -> list[tuple[float, float, int]]:
    """(x, y, spin) of each rotor in the body frame; spin +1 is counterclockwise seen from
    above, whose drag torque on the body is clockwise (negative about z)."""
    d = params.arm / math.sqrt(2.0)
    return [(d, -d, 1), (d, d, -1), (-d, d, 1), (-d, -d, -1)]


def quadrotor_mjcf(params: QuadrotorParams, position=(0.0, 0.0, 1.0),
                   fixed_vehicle: bool = False) -> str:
    """MJCF text of the vehicle at ``position`` with the load hanging below it. With
    ``fixed_vehicle`` the vehicle is welded to the world (a pendulum test rig)."""
    p = params
    x, y, z = (float(v) for v in position)
    ixx, iyy, izz = p.inertia
    rotors, actuators = [], []
    for k, (rx, ry, spin) in enumerate(rotor_layout(p)):
        rotors.append(f'<site name="rotor{k}" pos="{rx:.6f} {ry:.6f} 0.02" size="0.06 0.005" '
                      f'type="cylinder" rgba="0.8 0.8 0.8 0.5"/>')
        actuators.append(
            f'<general name="thrust{k}" site="rotor{k}" '
            f'gear="0 0 1 0 0 {-spin * p.torque_coefficient:.6f}" dyntype="filter" '
            f'dynprm="{p.motor_tau:.6f}" ctrllimited="true" '
            f'ctrlrange="0 {p.max_rotor_thrust:.6f}"/>')
    joint = '' if fixed_vehicle else '<freejoint name="vehicle"/>'
    d = p.arm / math.sqrt(2.0)
    arms = ' '.join(f'<geom type="capsule" fromto="{-d:.6f} {-s * d:.6f} 0.01 {d:.6f} {s * d:.6f} '
                    '0.01" size="0.008" mass="0"/>' for s in (1, -1))
    return f"""<mujoco model="swingfree_quadrotor">
  <option timestep="{p.timestep:.6f}" gravity="0 0 -9.81" integrator="RK4"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="vehicle" pos="{x:.6f} {y:.6f} {z:.6f}">
      {joint}
      <inertial pos="0 0 0" mass="{p.mass:.6f}" diaginertia="{ixx:.6f} {iyy:.6f} {izz:.6f}"/>
      <geom type="box" size="0.06 0.06 0.02" rgba="0.25 0.35 0.6 1" mass="0"/>
      {arms}
      <site name="attach" pos="0 0 0" size="0.005"/>
      {' '.join(rotors)}
    </body>
    <body name="load" pos="{x:.6f} {y:.6f} {z - p.cable_length:.6f}">
      <freejoint name="load"/>
      <geom type="sphere" size="{p.load_radius:.6f}" mass="{p.load_mass:.6f}" rgba="1 0.5 0.1 1"/>
      <site name="load_centre" pos="0 0 0" size="0.005"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="cable" limited="true" range="0 {p.cable_length:.6f}" width="0.003"
             solreflimit="0.004 1">
      <site site="attach"/>
      <site site="load_centre"/>
    </spatial>
  </tendon>
  <actuator>
    {' '.join(actuators)}
  </actuator>
</mujoco>
"""
