"""The swing filter against the tracking vehicle's rigid pendulum: noise, latency, dropouts,
outliers, wind, another cable, a wrong noise setting. No ROS."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.estimation import MocapStateEstimator
from swingfree_core.dynamics.kalman import KalmanSettings, SwingKalmanFilter
from swingfree_core.dynamics.mocap import MocapChannel
from swingfree_core.dynamics.state import LoadParams
from swingfree_core.dynamics.vehicle import TrackingVehicle


def fly(noise=0.0, latency=0.0, dropout=0.0, seconds=8.0, cable=0.62, swing=(0.12, -0.08),
        wind=(0.0, 0.0, 0.0), spikes=(), jump_at=None, settings=None, seed=0, rate=100.0,
        commands=True):
    """Figure-eight-ish setpoints at 50 Hz, mocap at ``rate``; yields (t, estimate, truth,
    least-squares estimate or None) at every tick after 1 s."""
    vehicle = TrackingVehicle(position=(0.0, 0.0, 1.0), swing=swing,
                              load=LoadParams(cable_length=cable))
    vehicle.load_force = np.asarray(wind, float)
    mocap = MocapChannel(noise, latency, dropout, seed)
    kf = SwingKalmanFilter(0.62, settings or KalmanSettings(position_std=max(noise, 2e-4)))
    ls = MocapStateEstimator(window=0.05)
    t, tick, out = 0.0, 0, []
    dt = 1.0 / rate
    spikes = list(spikes)
    offset = np.zeros(3)
    while t < seconds - 1e-9:
        if round(t / 0.02, 6) % 1 == 0:  # a tick: command, then read the estimate
            p = np.array([0.4 * math.sin(0.9 * t), 0.3 * math.sin(1.7 * t), 1.0])
            v = np.array([0.36 * math.cos(0.9 * t), 0.51 * math.cos(1.7 * t), 0.0])
            a = np.array([-0.324 * math.sin(0.9 * t), -0.867 * math.sin(1.7 * t), 0.0])
            vehicle.command(p, v, a)
            if commands:
                kf.add_acceleration(t, a)
            if t > 1.0 and kf.ready:
                try:
                    least = ls.state(t, 1.0)
                except Exception:  # noqa: BLE001
                    least = None
                out.append((t, kf.state_at(t), vehicle.state.copy(), least))
            tick += 1
        vehicle.advance(dt)
        t += dt
        if jump_at is not None and abs(t - jump_at) < dt / 2:
            offset = np.array([0.3, 0.0, 0.0])  # the mocap's origin moves for good
        mocap.capture(t, vehicle.vehicle_position + offset, vehicle.load_position + offset)
        for stamp, pv, pl in mocap.deliver(t):
            if spikes and stamp >= spikes[0]:
                spikes.pop(0)
                pv = pv + np.array([0.5, -0.4, 0.3])
            kf.add_vehicle(stamp, pv)
            kf.add_load(stamp, pl)
            ls.add_vehicle(stamp, pv)
            ls.add_load(stamp, pl)
    return kf, out


def errors(out, key=slice(6, 10)):
    return np.degrees(np.array([e[1][key] - e[2][key] for e in out]))


def test_noise_free_estimates_follow_the_pendulum_closely():
    kf, out = fly()
    e = np.abs(errors(out))
    assert np.percentile(e[:, :2], 99) < 0.05   # angles [deg]
    assert np.percentile(e[:, 2:], 99) < 1.0    # rates [deg/s]: the linear model's limit
    assert kf.refused == 0 and kf.resets == 0
    position = np.array([o[1][:3] - o[2][:3] for o in out])
    assert np.max(np.abs(position)) < 1e-3


@pytest.mark.parametrize('rate', [100.0, 1000.0])
def test_with_noise_the_rates_beat_the_least_squares_window(rate):
    kf, out = fly(noise=0.001, rate=rate)
    e = errors(out)
    ls = np.degrees(np.array([o[3][6:10] - o[2][6:10] for o in out if o[3] is not None]))
    kf_rate, ls_rate = np.std(e[:, 2:]), np.std(ls[:, 2:])
    assert kf_rate < 0.5 * ls_rate, (kf_rate, ls_rate)
    assert np.std(e[:, :2]) < np.std(ls[:, :2])


def test_latency_is_predicted_away():
    # With 50 ms of mocap latency, the estimate at the tick's time is what the load does
    # now; the latest measurement itself is 50 ms old.
    _, late = fly(latency=0.05)
    _, prompt = fly(latency=0.0)
    e_late, e_prompt = np.abs(errors(late)), np.abs(errors(prompt))
    assert np.percentile(e_late[:, :2], 99) < 0.3
    assert np.percentile(e_late[:, :2], 99) < 4 * np.percentile(e_prompt[:, :2], 99) + 0.05
    # Against using the 50 ms old angle as if it were now:
    stale = np.degrees(np.array([late[k - 2][2][6:8] - late[k][2][6:8]
                                 for k in range(2, len(late))]))
    assert np.percentile(e_late[:, :2], 90) < 0.2 * np.percentile(np.abs(stale), 90)


def test_dropouts_are_ridden_through():
    kf, out = fly(dropout=0.3, noise=0.0005, seed=4)
    e = np.abs(errors(out))
    assert np.percentile(e[:, :2], 99) < 0.3 and np.percentile(e[:, 2:], 99) < 3.0


def test_outliers_are_refused_and_a_real_jump_is_followed():
    kf, out = fly(spikes=(2.0, 3.3, 4.1, 5.0, 6.2))
    assert kf.refused >= 5
    e = np.abs(errors(out))
    assert np.max(e[:, :2]) < 0.1  # the spikes never reached the estimate
    kf, out = fly(jump_at=4.0)  # the mocap origin shifts 0.3 m and stays there
    after = [o for o in out if o[0] > 4.3]
    position = np.array([o[1][:3] - (o[2][:3] + [0.3, 0.0, 0.0]) for o in after])
    assert kf.resets >= 1 and np.max(np.abs(position)) < 0.01


def test_wind_is_estimated_as_the_angle_the_load_hangs_at():
    wind = (0.4, -0.25, 0.0)
    kf, _ = fly(wind=wind, seconds=10.0, swing=(0.0, 0.0))
    phi_eq, theta_eq = kf.equilibrium()
    # phi is the y-axis angle, theta the x-axis one; the load leans with the wind.
    assert theta_eq == pytest.approx(wind[0] / 9.81, abs=0.004)
    assert phi_eq == pytest.approx(wind[1] / 9.81, abs=0.004)


def test_the_cable_length_is_measured():
    kf, out = fly(cable=0.48)
    assert kf.cable_length == pytest.approx(0.48, abs=1e-3)
    assert np.percentile(np.abs(errors(out)[:, :2]), 99) < 0.1


def test_a_noise_setting_too_low_is_learnt_from_the_innovations():
    told = KalmanSettings(position_std=0.001)
    kf, out = fly(noise=0.004, settings=told, seed=2)
    assert math.sqrt(kf.position_variance) == pytest.approx(0.004, rel=0.35)
    kf_right, out_right = fly(noise=0.004, seed=2)
    assert np.std(errors(out)[:, 2:]) < 1.5 * np.std(errors(out_right)[:, 2:])


def test_bad_inputs_are_refused_and_change_nothing():
    kf = SwingKalmanFilter(0.62)
    assert not kf.add_load(0.0, (0.0, 0.0, 0.4))  # no vehicle yet
    assert kf.add_vehicle(0.0, (0.0, 0.0, 1.0))
    for bad in [(math.nan, 0, 1), (0, math.inf, 1), (1, 2)]:
        assert not kf.add_vehicle(0.01, bad)
        assert not kf.add_load(0.01, bad)
    assert not kf.add_vehicle(math.nan, (0.0, 0.0, 1.0))
    assert not kf.add_acceleration(0.01, (math.nan, 0.0, 0.0))
    assert kf.add_vehicle(0.02, (0.0, 0.0, 1.0))
    assert not kf.add_vehicle(0.01, (0.0, 0.0, 1.0))  # older than the estimate
    state = kf.state_at(0.02)
    assert np.all(np.isfinite(state)) and np.allclose(state[:3], (0.0, 0.0, 1.0))
