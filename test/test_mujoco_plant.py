"""The MuJoCo quadrotor: hover, the loops' step responses, the pendulum, a slack cable, energy,
and a whole mission on it.

Rise times (10 % to 90 %) measured here, with the default gains, are in the README's table of
the plant; these tests hold them to bounds.
"""

import math

import numpy as np
import pytest

from swingfree_core.plants.cascade import CascadeController
from swingfree_core.plants.mujoco_vehicle import MujocoVehicle
from swingfree_core.plants.quadrotor import QuadrotorParams

G = 9.81


def rise_time(t, x, target):
    """10 % to 90 % rise time of x(t) towards target (from x[0])."""
    frac = (np.asarray(x) - x[0]) / (target - x[0])
    return t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)]


def run(vehicle, seconds, every=0.002, probe=lambda v: v.vehicle_position):
    n = int(round(seconds / every))
    t = np.arange(1, n + 1) * every
    out = []
    for _ in range(n):
        vehicle.advance(every)
        out.append(probe(vehicle))
    return t, np.array(out)


def test_hover_holds_at_the_thrust_that_carries_vehicle_and_load():
    v = MujocoVehicle(position=(0.3, -0.2, 1.5))
    _, pos = run(v, 3.0, every=0.01)
    assert np.abs(pos - [0.3, -0.2, 1.5]).max() < 1e-3
    thrust = v.data.actuator_force.sum()
    assert thrust == pytest.approx(QuadrotorParams().total_mass * G, rel=2e-3)
    assert np.allclose(v.attitude, [0, 0, 0, 1], atol=1e-6)
    assert abs(v.cable_slack) < 1e-3 and abs(v.load_position[2] - (1.5 - 0.62)) < 1e-3


def test_position_step_responses():
    for axis, rise_bound in ((0, (0.4, 1.0)), (2, (0.3, 0.9))):
        v = MujocoVehicle(position=(0.0, 0.0, 1.0))
        target = np.array([0.0, 0.0, 1.0])
        target[axis] += 0.5
        v.command(target, np.zeros(3), np.zeros(3))
        t, pos = run(v, 4.0)
        x = pos[:, axis]
        rise = rise_time(t, x, target[axis])
        assert rise_bound[0] < rise < rise_bound[1], (axis, rise)
        overshoot = (x.max() - target[axis]) / 0.5
        assert overshoot < 0.2, (axis, overshoot)
        assert abs(x[-1] - target[axis]) < 0.02


def test_attitude_step_response():
    """The thrust vector tilted by 10 deg about x: the body follows within 0.15 s."""
    v = MujocoVehicle(position=(0.0, 0.0, 1.0))
    tilt = math.radians(10.0)
    weight = v.params.total_mass * G
    force = np.array([0.0, -math.sin(tilt), math.cos(tilt)]) * weight / math.cos(tilt)
    v.controller.thrust_vector = lambda a: force  # hold the attitude setpoint fixed
    t, roll = run(v, 0.6, probe=lambda s: 2 * math.atan2(s.attitude[0], s.attitude[3]))
    rise = rise_time(t, roll, tilt)
    assert 0.05 < rise < 0.25, rise
    assert abs(roll[-1] - tilt) < math.radians(0.5)
    assert roll.max() < tilt * 1.15


@pytest.mark.parametrize('length', [0.62, 1.0])
def test_free_pendulum_period_at_small_amplitude(length):
    v = MujocoVehicle(position=(0, 0, 2.0), swing=(0.0, math.radians(3.0)),
                      params=QuadrotorParams(cable_length=length, load_drag=0.0),
                      fixed_vehicle=True)
    t, theta = run(v, 8.0, every=0.002, probe=lambda s: s.state[7])
    crossings = t[1:][(theta[:-1] < 0) & (theta[1:] >= 0)]
    period = np.mean(np.diff(crossings))
    assert period == pytest.approx(2 * math.pi * math.sqrt(length / G), rel=0.02)


def test_the_free_load_keeps_its_energy():
    v = MujocoVehicle(position=(0, 0, 2.0), swing=(math.radians(20.0), math.radians(-10.0)),
                      params=QuadrotorParams(load_drag=0.0), fixed_vehicle=True)
    m = v.params.load_mass

    def energy(s):
        q = s.data.qvel[0:3]
        return 0.5 * m * float(q @ q) + m * G * s.load_position[2]
    _, e = run(v, 10.0, every=0.01, probe=energy)
    swing_energy = e.max() - m * G * (2.0 - 0.62)
    assert (e.max() - e.min()) < 0.01 * swing_energy  # within 1 % over 10 s


def test_in_free_fall_the_cable_goes_slack_then_taut_without_blowing_up():
    v = MujocoVehicle(position=(0.0, 0.0, 3.0))
    v.advance(0.5)
    # Rotors off for 0.4 s: the vehicle drops, then pulls out; meanwhile the load is thrown.
    v.controller.rotor_thrusts = lambda f, r, w: [0.0] * 4
    v.push([0.0, 0.0, 2.0])  # along a taut cable a push is taken up: nothing happens ...
    v.data.qvel[8] += 1.5    # ... so throw the load upwards directly
    slack = []
    for _ in range(40):
        v.advance(0.01)
        slack.append(v.cable_slack)
    del v.controller.rotor_thrusts
    for _ in range(300):
        v.advance(0.01)
        slack.append(v.cable_slack)
    slack = np.array(slack)
    assert slack.max() > 0.2             # it went slack
    assert np.all(np.isfinite(v.data.qpos)) and np.abs(v.data.qvel).max() < 20
    assert abs(slack[-50:]).max() < 0.005  # and taut again, hanging
    assert v.cable_slack > -0.01           # never stretched beyond a centimetre
    assert abs(v.vehicle_position[2] - 3.0) < 0.05


def test_knock_and_push_act_across_the_cable():
    v = MujocoVehicle(position=(0, 0, 1.0))
    v.knock([0.0, 0.7])
    rates = v.state[8:10]
    assert rates == pytest.approx([0.0, 0.7], abs=1e-3)
    v = MujocoVehicle(position=(0, 0, 1.0))
    v.push([0.31, 0.0, 0.5])
    assert v.state[9] == pytest.approx(0.31 / 0.62, rel=1e-3) and v.state[8] == 0.0


def test_wind_tilts_the_load_by_its_force():
    v = MujocoVehicle(position=(0, 0, 1.5), params=QuadrotorParams(load_drag=0.0))
    v.load_force = np.array([1.5, 0.0, 0.0])
    v.advance(12.0)
    theta = v.state[7]
    assert theta == pytest.approx(math.atan2(1.5, G), abs=math.radians(1.0))


def test_controller_mixer_inverts_the_allocation():
    c = CascadeController(QuadrotorParams())
    thrusts = c._unmix(12.0, 0.1, -0.05, 0.01)
    f, tx, ty, tz = c.mix @ np.array(thrusts)
    assert (f, tx, ty, tz) == pytest.approx((12.0, 0.1, -0.05, 0.01))


@pytest.fixture(scope='module')
def planner():
    from swingfree_core.planning.greedy import GreedyPlanner
    from swingfree_core.planning.psi_file import load_psi_file
    from swingfree_core.resources import params_dir
    return GreedyPlanner(load_psi_file(params_dir() / 'psi_3d.yaml'))


def test_a_whole_mission_on_the_plant_reaches_every_waypoint(planner):
    import yaml

    from swingfree_core.evaluation.flight_sim import Disturbances, fly_waypoints
    from swingfree_core.resources import params_dir
    doc = yaml.safe_load((params_dir() / 'mission_9.yaml').read_text())
    for method in ('closed_loop', 'open_loop'):
        segments = fly_waypoints(planner, doc['start'], doc['waypoints'], method,
                                 Disturbances(plant='mujoco'))
        assert len(segments) == 9
        for seg in segments:
            assert seg.arrival_time_s is not None and seg.final_distance_m < 0.06, (method, seg)
        if method == 'closed_loop':
            assert max(s.residual_swing_deg for s in segments) < 0.5


@pytest.mark.parametrize('start', [(-2.0, -2.0, 1.0), (1.5, 1.5, 1.0), (2.0, -1.0, 2.4)])
def test_the_coupled_preset_damps_a_knock_on_the_plant_and_arrives(start):
    """A 40 deg/s knock at 3 s, in closed loop on the plant: the settle under way is knocked
    off, and a new one waits until the greedy law has damped the swing. Restarted at once, a
    settle was knocked off again and again on this plant's lag, and from these starts the
    load swung at 10-12 deg for 15-25 s."""
    import dataclasses

    from swingfree_core.evaluation.disturbances import CASES
    from swingfree_core.evaluation.flight_sim import fly_waypoints
    from swingfree_core.planning.greedy import GreedyPlanner
    from swingfree_core.planning.psi_file import load_psi_file
    from swingfree_core.resources import params_dir
    coupled = GreedyPlanner(load_psi_file(params_dir() / 'psi_coupled.yaml'),
                            max_swing_deg=10.0, settle_s=1.2)
    knock = dataclasses.replace(CASES['knock 40 deg/s at 3 s'], plant='mujoco')
    seg = fly_waypoints(coupled, start, [np.array([0.0, 0.0, 1.0])], 'closed_loop', knock)[0]
    assert seg.arrival_time_s is not None and seg.arrival_time_s < 9.0, seg
    assert seg.residual_swing_deg < 0.5


def test_the_plant_as_a_simulator_keeps_one_vehicle_per_trajectory(planner):
    from swingfree_core.dynamics.state import make_state
    from swingfree_core.evaluation.experiments import hold, make_simulator
    from swingfree_core.planning.arrival import ArrivalRule
    from swingfree_core.planning.rollout import rollout
    sim = make_simulator('mujoco')
    starts = np.stack([make_state((-1.0, 0.5, 0.2)), make_state((0.8, -0.6, -0.4))])
    result = rollout(planner, sim, starts, 4.0, ArrivalRule.for_load(sim.load))
    held = hold(sim, result.final_states(), seconds=1.0)
    assert sim.vehicles_started == 2  # every later step continued the same two vehicles
    assert np.all(np.isfinite(held))
    # The plant moved the way the actions pushed it: towards the goal from both starts.
    assert np.all(np.linalg.norm(result.final_states()[:, :3], axis=1) < 0.5)


@pytest.mark.parametrize('vehicle_mass, load_mass', [(0.03, 0.005), (2.5, 0.6)])
def test_another_vehicle_and_load_hover_and_step_alike(vehicle_mass, load_mass):
    from swingfree_core.plants.quadrotor import vehicle_params
    params = vehicle_params(vehicle_mass, load_mass)
    v = MujocoVehicle(position=(0.0, 0.0, 1.0), params=params)
    _, pos = run(v, 2.0, every=0.01)
    assert np.abs(pos - [0, 0, 1.0]).max() < 1e-3
    assert v.data.actuator_force.sum() == pytest.approx((vehicle_mass + load_mass) * G,
                                                         rel=2e-3)
    v.command([0.5, 0.0, 1.0], np.zeros(3), np.zeros(3))
    t, pos = run(v, 4.0)
    assert 0.4 < rise_time(t, pos[:, 0], 0.5) < 1.0 and abs(pos[-1, 0] - 0.5) < 0.02
