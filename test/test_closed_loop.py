"""The closed loop in the core: the policy as state feedback, its safety, and the flights
it makes on the tracking vehicle against open loop. No ROS."""

import math
from pathlib import Path

import numpy as np
import pytest

from swingfree_core.dynamics.state import make_state
from swingfree_core.evaluation.disturbances import CASES
from swingfree_core.evaluation.flight_sim import Disturbances, fly_waypoints
from swingfree_core.flight.closed_loop import ClosedLoopPolicy
from swingfree_core.flight.closed_loop_flight import ClosedLoopFlight
from swingfree_core.flight.geofence import Geofence
from swingfree_core.flight.plan import Setpoint, plan_flight
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file

PLANNER = GreedyPlanner(load_psi_file(Path(__file__).resolve().parents[1] / 'params/psi_3d.yaml'))
GOAL = np.array([0.0, 0.0, 1.0])
START = (-2.0, -2.0, 1.0)


def test_on_the_model_the_closed_loop_flies_the_open_loop_plan_exactly():
    start = make_state((-1.0, 0.5, 1.4), swing=(0.05, -0.03))
    plan = plan_flight(PLANNER, start, GOAL, 15.0, ArrivalRule())
    policy = ClosedLoopPolicy(PLANNER, GOAL, start[:3], start[3:6], ArrivalRule())
    swing = start[6:10]
    for k in range(len(plan.actions)):
        tick = policy.tick(k * plan.tau, swing)
        sample = plan.sample(k * plan.tau + 1e-12)
        np.testing.assert_allclose(tick.setpoint.position, plan.states[k, :3], atol=1e-9)
        np.testing.assert_allclose(tick.setpoint.acceleration, plan.actions[k], atol=1e-12)
        np.testing.assert_allclose(sample.position, plan.states[k, :3], atol=1e-9)
        swing = policy.model_swing(swing, tick.setpoint.acceleration)
    end = policy.tick(len(plan.actions) * plan.tau, swing)
    np.testing.assert_allclose(end.setpoint.position, plan.states[-1, :3], atol=1e-9)
    np.testing.assert_allclose(swing, plan.states[-1, 6:10], atol=1e-9)
    # A late tick moves the reference exactly as far as the time that passed.
    late = ClosedLoopPolicy(PLANNER, GOAL, start[:3], start[3:6], ArrivalRule())
    a0 = late.tick(0.0, start[6:10]).setpoint.acceleration
    expected = start[:3] + start[3:6] * 0.05 + 0.5 * a0 * 0.05 ** 2
    np.testing.assert_allclose(late.tick(0.05, start[6:10]).setpoint.position, expected,
                               atol=1e-12)


@pytest.mark.parametrize('case', ['knock 40 deg/s at 3 s', 'cable 0.45 m', 'cable 0.80 m',
                                  '10 deg initial swing', 'latency 20 ms + noise 1 mm'])
def test_disturbed_flights_settle_to_a_fifth_of_open_loop(case):
    closed = fly_waypoints(PLANNER, START, [GOAL], 'closed_loop', CASES[case])[0]
    opened = fly_waypoints(PLANNER, START, [GOAL], 'open_loop', CASES[case])[0]
    assert closed.residual_swing_deg <= 0.3
    assert closed.residual_swing_deg <= opened.residual_swing_deg / 5
    assert closed.arrival_time_s is not None and closed.final_distance_m < 0.02


def test_nominal_closed_loop_keeps_the_open_loop_timing_and_swing():
    closed = fly_waypoints(PLANNER, START, [GOAL], 'closed_loop')[0]
    opened = fly_waypoints(PLANNER, START, [GOAL], 'open_loop')[0]
    assert closed.arrival_time_s == pytest.approx(opened.arrival_time_s, rel=0.05)
    assert closed.max_swing_deg <= 1.05 * opened.max_swing_deg
    assert closed.residual_swing_deg < 0.1


def test_through_missed_ticks_the_closed_loop_still_arrives_and_damps_the_swing():
    """A share of the node's ticks never come (a loaded ground station) and the vehicle
    flies the last setpoint through each gap: with three in ten missed, from two starts with
    a knock, the closed loop still arrives and damps the swing (``bench/missed_ticks.py``
    measures more shares); with every tick after the first missed, nothing moves it on."""
    for seed, (start, goal) in enumerate(((START, GOAL), ((1.5, -1.0, 1.6), (-0.5, 1.0, 0.9)))):
        nominal = fly_waypoints(PLANNER, start, [goal], 'closed_loop',
                                Disturbances(knock_at=2.0))[0]
        (missed,) = fly_waypoints(PLANNER, start, [goal], 'closed_loop', Disturbances(
            missed_ticks=0.3, seed=seed, knock_at=2.0))
        assert missed.arrival_time_s is not None and missed.final_distance_m < 0.03
        assert missed.residual_swing_deg <= 0.35
        assert missed.max_swing_deg <= 1.25 * nominal.max_swing_deg
    (stuck,) = fly_waypoints(PLANNER, (-0.5, 0.0, 1.0), [GOAL], 'closed_loop',
                             Disturbances(missed_ticks=1.0), max_duration=4.0, hold_s=1.0)
    assert stuck.arrival_time_s is None and stuck.final_distance_m > 0.2


def test_other_starts_and_a_second_waypoint_settle_too():
    segments = fly_waypoints(PLANNER, (1.5, -1.0, 1.6), [(-0.5, 1.0, 0.9), (1.0, 1.0, 1.2)],
                             'closed_loop', Disturbances(knock_at=2.0, knock_deg_s=(-25, 30),
                                                         noise_std=0.0005, latency=0.01))
    assert all(s.residual_swing_deg < 0.3 for s in segments)


def flight(fence=None, limit=30.0):
    f = ClosedLoopFlight(PLANNER, fence, limit, 0.62, 0.25)
    f.start(GOAL, 1.0, 7, ArrivalRule())
    return f


def hold(position=(-1.0, -1.0, 1.0)):
    return Setpoint(np.array(position, float), np.zeros(3), np.zeros(3), 0.0)


def test_a_policy_takes_over_at_its_time_zero_from_the_reference():
    f = flight()
    assert f.tick(0.98, hold(), np.zeros(4), 0.62).setpoint is None  # not yet: the hold
    first = f.tick(1.0, hold(), np.zeros(4), 0.62)
    np.testing.assert_allclose(first.setpoint.position, hold().position)
    assert f.plan_id == 7 and not first.notes
    # A second plan takes over from the first one's reference, wherever that is by then.
    for k in range(30):
        f.tick(1.02 + 0.02 * k, hold(), np.zeros(4), 0.62)
    reference = f.policy.position.copy()
    f.start((1.0, 0.0, 1.2), 1.62, 8, ArrivalRule())
    again = f.tick(1.62, hold(), np.zeros(4), 0.62)
    np.testing.assert_allclose(again.setpoint.position, reference)
    assert f.plan_id == 8


def test_without_mocap_it_flies_the_model_and_resumes_when_mocap_returns():
    f = flight()
    f.tick(1.0, hold(), np.array([0.05, 0.0, 0.0, 0.0]), 0.62)
    stale = f.tick(1.02, hold(), None, 0.62)
    assert stale.setpoint is not None and 'mocap stale' in stale.notes[0]
    assert f.tick(1.04, hold(), None, 0.62).notes == []  # said once
    back = f.tick(1.06, hold(), np.zeros(4), 0.62)
    assert back.notes == ['mocap fresh again: closed loop resumed']
    assert f.dead_reckoned_ticks == 2


@pytest.mark.parametrize('swing, distance, reason', [
    ((0.6, 0.0, 0.0, 0.0), 0.62, 'swing 34.4 deg is beyond swing_limit 30 deg'),
    ((0.0, -0.7, 0.0, 0.0), 0.62, 'beyond swing_limit'),
    ((0.0, 0.0, 0.0, 0.0), 0.30, 'cable looks slack'),
    ((0.0, 0.0, 0.0, 0.0), 1.50, 'cable looks slack'),
    ((0.0, 0.0, 0.0, 0.0), math.nan, 'cable looks slack'),
])
def test_it_aborts_on_a_wild_swing_or_a_slack_cable(swing, distance, reason):
    result = flight().tick(1.0, hold(), np.array(swing), distance)
    assert result.setpoint is None and reason in result.abort


def test_it_aborts_before_a_setpoint_or_its_load_leaves_the_geofence():
    low = Geofence((-2.0, -2.0, 0.45), (2.0, 2.0, 2.5))  # the load hangs at 0.38 m
    result = flight(low).tick(1.0, hold(), np.zeros(4), 0.62)
    assert result.setpoint is None and 'its load' in result.abort and 'geofence' in result.abort
    small = Geofence((-1.2, -1.2, 0.0), (-0.9, -0.9, 2.5))  # the flight soon leaves it
    f = flight(small)
    aborted = None
    for k in range(200):
        result = f.tick(1.0 + 0.02 * k, hold(), np.zeros(4), 0.62)
        if result.abort:
            aborted = result.abort
            break
        assert small.contains(result.setpoint.position)
    assert aborted is not None and 'closed-loop setpoint' in aborted


def test_a_plan_handed_over_late_starts_from_what_was_sent_last():
    f = flight()
    sent = hold((-0.9, -1.1, 1.05))  # the plan's sample 0.2 s in would be elsewhere
    late = Setpoint(np.array([-0.8, -0.8, 1.0]), np.array([0.5, 0.5, 0.0]), np.zeros(3), 0.2)
    first = f.tick(1.2, late, np.zeros(4), 0.62, previous=sent)
    np.testing.assert_allclose(first.setpoint.position, sent.position)


def test_it_aborts_before_its_reference_gets_faster_than_the_limit():
    f = ClosedLoopFlight(PLANNER, None, 30.0, 0.62, 0.4, max_speed=0.3)
    f.start(GOAL, 0.0, 1, ArrivalRule())
    reasons = [f.tick(0.02 * k, hold((-2.0, -2.0, 1.0)), np.zeros(4), 0.62).abort
               for k in range(200)]
    aborted = [r for r in reasons if r]
    assert aborted and 'above max_setpoint_speed 0.3 m/s' in aborted[0]
