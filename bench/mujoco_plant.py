"""Speed of the MuJoCo plant, and the evidence for its cable: a tendon against a chain.

1. Real-time factor of the plant with its controller (``MujocoVehicle.advance``, a new
   setpoint every 20 ms as the node streams them) and of MuJoCo's step alone on the same
   model, side by side, median of --repeats runs of --seconds simulated seconds each.
2. Step responses of the position and attitude loops, the free pendulum's period and the
   free load's energy, measured as ``test/test_mujoco_plant.py`` checks them.
3. The cable as a spatial tendon with a length limit (what the plant uses) against a chain of
   --links capsule links on ball joints carrying the same total mass in the load: steps per
   second, the small-swing period against 2 pi sqrt(L / g), and whether a thrown load's
   cable goes slack (the distance between the ends falls below L).

    python bench/mujoco_plant.py [--seconds 30] [--repeats 5] [--links 10]
"""

import argparse
import json
import math
import time

import mujoco
import numpy as np

from swingfree_core.plants.mujoco_vehicle import MujocoVehicle
from swingfree_core.plants.quadrotor import QuadrotorParams

G = 9.81


def real_time_factor(seconds: float, with_controller: bool) -> float:
    vehicle = MujocoVehicle(position=(0.0, 0.0, 1.0))
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    if with_controller:
        for k in range(int(seconds / 0.02)):
            if k % 100 == 0:  # a new waypoint every 2 s, tracked through 50 Hz setpoints
                target = rng.uniform(-1, 1, 3)
            vehicle.command(target, np.zeros(3), np.zeros(3))
            vehicle.advance(0.02)
    else:
        vehicle.data.ctrl[:] = vehicle.params.total_mass * G / 4
        for _ in range(int(seconds / vehicle.params.timestep)):
            mujoco.mj_step(vehicle.model, vehicle.data)
    return seconds / (time.perf_counter() - start)


def chain_mjcf(links: int, length: float, load_mass: float, timestep: float) -> str:
    """A fixed pivot, ``links`` capsules on ball joints (1 g each), the load at the end."""
    seg = length / links
    body = (f'<body name="load" pos="0 0 {-seg:.6f}"><geom type="sphere" size="0.03" '
            f'mass="{load_mass:.6f}"/><site name="end"/></body>')
    for k in reversed(range(links)):
        pos = '0 0 0' if k == 0 else f'0 0 {-seg:.6f}'
        body = (f'<body name="link{k}" pos="{pos}"><joint type="ball" damping="0"/>'
                f'<geom type="capsule" fromto="0 0 0 0 0 {-seg:.6f}" size="0.002" '
                f'mass="0.001"/>{body}</body>')
    return (f'<mujoco><option timestep="{timestep}" integrator="RK4"/><worldbody>'
            f'<body name="pivot" pos="0 0 2"><site name="top"/>{body}</body>'
            '</worldbody></mujoco>')


def tendon_mjcf(length: float, load_mass: float, timestep: float) -> str:
    return (f'<mujoco><option timestep="{timestep}" integrator="RK4"/><worldbody>'
            '<body name="pivot" pos="0 0 2"><site name="top"/></body>'
            f'<body name="load" pos="0 0 {2 - length:.6f}"><freejoint/><geom type="sphere" '
            f'size="0.03" mass="{load_mass:.6f}"/><site name="end"/></body></worldbody>'
            f'<tendon><spatial limited="true" range="0 {length:.6f}" solreflimit="0.004 1">'
            '<site site="top"/><site site="end"/></spatial></tendon></mujoco>')


def cable_study(model_xml: str, length: float, chain: bool) -> dict:
    model = mujoco.MjModel.from_xml_string(model_xml)
    data = mujoco.MjData(model)
    load = model.body('load').id
    tilt = math.radians(3.0)
    if chain:  # every ball joint turned by the same small angle about y
        q = [math.cos(tilt / 2), 0.0, math.sin(tilt / 2), 0.0]
        for j in range(model.njnt):
            data.qpos[model.jnt_qposadr[j]:model.jnt_qposadr[j] + 4] = q if j == 0 else \
                [1, 0, 0, 0]
    else:
        data.qpos[0:3] = [length * math.sin(tilt), 0.0, 2 - length * math.cos(tilt)]
    mujoco.mj_forward(model, data)
    n = int(8.0 / model.opt.timestep)
    xs = np.empty(n)
    start = time.perf_counter()
    for k in range(n):
        mujoco.mj_step(model, data)
        xs[k] = data.xpos[load][0]
    steps_per_s = n / (time.perf_counter() - start)
    t = np.arange(1, n + 1) * model.opt.timestep
    up = t[1:][(xs[:-1] < 0) & (xs[1:] >= 0)]
    period = float(np.mean(np.diff(up)))
    # Throw the load upwards: does the distance between the ends fall below the length?
    if chain:
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
    dof = model.body_dofadr[load] if not chain else None
    if dof is not None:
        data.qvel[dof + 2] += 2.0
    else:
        data.xfrc_applied[load, 2] = 40.0  # a 0.1 s upward kick on the chain's load
    shortest = length
    for k in range(int(1.0 / model.opt.timestep)):
        if chain and k == int(0.1 / model.opt.timestep):
            data.xfrc_applied[load, 2] = 0.0
        mujoco.mj_step(model, data)
        top = data.site_xpos[model.site('top').id]
        shortest = min(shortest, float(np.linalg.norm(data.xpos[load] - top)))
    ideal = 2 * math.pi * math.sqrt(length / G)
    return {'steps_per_s': round(steps_per_s), 'period_s': round(period, 4),
            'period_error_pct': round(100 * (period / ideal - 1), 2),
            'shortest_end_distance_m': round(shortest, 3), 'slack': shortest < 0.95 * length}


def responses() -> dict:
    """Step responses, pendulum period and energy, measured the way the tests check them."""
    def run(v, seconds, probe, every=0.002):
        out = []
        for _ in range(int(round(seconds / every))):
            v.advance(every)
            out.append(probe(v))
        return np.arange(1, len(out) + 1) * every, np.array(out)

    def rise(t, x, target):
        frac = (x - x[0]) / (target - x[0])
        return float(t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)])

    out = {}
    for axis, name in ((0, 'x'), (2, 'z')):
        v = MujocoVehicle(position=(0.0, 0.0, 1.0))
        target = np.array([0.0, 0.0, 1.0])
        target[axis] += 0.5
        v.command(target, np.zeros(3), np.zeros(3))
        t, x = run(v, 4.0, lambda s, axis=axis: s.vehicle_position[axis])
        out[f'position_step_{name}'] = {'rise_10_90_s': round(rise(t, x, target[axis]), 3),
                                        'overshoot_pct': round(100 * (x.max() - target[axis])
                                                               / 0.5, 1)}
    v = MujocoVehicle(position=(0.0, 0.0, 1.0))
    tilt = math.radians(10.0)
    force = np.array([0.0, -math.sin(tilt), math.cos(tilt)]) * v.params.total_mass * G \
        / math.cos(tilt)
    v.controller.thrust_vector = lambda a: force
    t, roll = run(v, 0.6, lambda s: 2 * math.atan2(s.attitude[0], s.attitude[3]))
    out['attitude_step_10deg'] = {'rise_10_90_s': round(rise(t, roll, tilt), 3),
                                  'overshoot_pct': round(100 * (roll.max() / tilt - 1), 1)}
    v = MujocoVehicle(position=(0, 0, 2.0), swing=(0.0, math.radians(3.0)),
                      params=QuadrotorParams(load_drag=0.0), fixed_vehicle=True)
    t, theta = run(v, 8.0, lambda s: s.state[7])
    up = t[1:][(theta[:-1] < 0) & (theta[1:] >= 0)]
    ideal = 2 * math.pi * math.sqrt(v.params.cable_length / G)
    out['pendulum_period_error_pct'] = round(100 * (float(np.mean(np.diff(up))) / ideal - 1), 3)
    v = MujocoVehicle(position=(0, 0, 2.0), swing=(math.radians(20.0), math.radians(-10.0)),
                      params=QuadrotorParams(load_drag=0.0), fixed_vehicle=True)
    m = v.params.load_mass
    _, e = run(v, 10.0, lambda s: 0.5 * m * float(s.data.qvel[0:3] @ s.data.qvel[0:3])
               + m * G * s.load_position[2], every=0.01)
    swing_energy = e.max() - m * G * (2.0 - v.params.cable_length)
    out['free_load_energy_drift_pct_10s'] = round(100 * (e.max() - e.min()) / swing_energy, 4)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=30.0)
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--links', type=int, default=10)
    args = parser.parse_args()
    with_c, physics = [], []
    for _ in range(args.repeats):  # interleaved, so the machine's noise falls on both
        with_c.append(real_time_factor(args.seconds, True))
        physics.append(real_time_factor(args.seconds, False))
    p = QuadrotorParams()
    report = {
        'simulated_s_per_run': args.seconds, 'repeats': args.repeats,
        'real_time_factor_plant_with_controller': round(float(np.median(with_c)), 1),
        'real_time_factor_physics_only': round(float(np.median(physics)), 1),
        'responses': responses(),
        'cable_tendon': cable_study(tendon_mjcf(p.cable_length, p.load_mass, p.timestep),
                                    p.cable_length, chain=False),
        f'cable_chain_{args.links}_links': cable_study(
            chain_mjcf(args.links, p.cable_length, p.load_mass, p.timestep), p.cable_length,
            chain=True),
    }
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
