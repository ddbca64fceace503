"""Flight planning, setpoint sampling and the state machine, without ROS."""

import random
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from swingfree_core.dynamics.estimation import MocapStateEstimator, StateUnavailable
from swingfree_core.dynamics.state import load_offset, make_state
from swingfree_core.flight.geofence import Geofence, PlanningError
from swingfree_core.flight.plan import FlightPlan, Setpoint, plan_flight
from swingfree_core.flight.step_limit import StepLimit
from swingfree_core.flight.supervisor import FlightSupervisor
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_ros.stream import FixedRateLoop

PLANNER = GreedyPlanner(load_psi_file(Path(__file__).resolve().parents[1] / 'params/psi_3d.yaml'))
FENCE = Geofence((-2.0, -2.0, 0.0), (2.0, 2.0, 2.5))
START = make_state((-1.0, -1.0, 1.0))
GOAL = np.array([1.0, 1.0, 1.0])


def make_plan():
    return plan_flight(PLANNER, START, GOAL, 15.0, ArrivalRule(), FENCE)


def test_plan_ends_at_the_goal_and_samples_continuously():
    plan = make_plan()
    assert plan.reached and np.linalg.norm(plan.states[-1, :3] - GOAL) <= 0.05
    t = np.arange(0.0, plan.duration + 0.5, 0.003)
    pos = np.array([plan.sample(x).position for x in t])
    assert np.max(np.linalg.norm(np.diff(pos, axis=0), axis=1)) < 0.01  # no jumps
    k = 37
    np.testing.assert_allclose(plan.sample(k * plan.tau).position, plan.states[k, :3])
    end = plan.sample(plan.duration + 1.0)
    np.testing.assert_allclose(end.velocity, 0.0)
    np.testing.assert_allclose(end.position, plan.states[-1, :3])


@pytest.mark.parametrize('goal,start,message', [
    ((np.nan, 0.0, 1.0), START, 'goal contains NaN or inf'),
    ((0.0, np.inf, 1.0), START, 'goal contains NaN or inf'),
    ((3.0, 0.0, 1.0), START, 'outside the geofence'),
    ((0.0, 0.0, 1.0), make_state((5.0, 0.0, 1.0)), 'start .* is outside the geofence'),
    ((0.0, 0.0, 1.0), make_state((np.nan, 0.0, 1.0)), 'start state contains NaN'),
])
def test_bad_requests_are_refused_with_a_reason(goal, start, message):
    with pytest.raises(PlanningError, match=message):
        plan_flight(PLANNER, start, goal, 15.0, ArrivalRule(), FENCE)


def test_a_plan_that_cannot_arrive_in_time_is_refused():
    with pytest.raises(PlanningError, match=r'cannot arrive within max_duration 2 s'):
        plan_flight(PLANNER, START, GOAL, 2.0, ArrivalRule(), FENCE)


def test_a_path_leaving_the_geofence_is_refused():
    tight = Geofence((-1.05, -1.05, 0.3), (1.05, 1.05, 1.05))  # room for the hanging load
    fast = make_state((-1.0, -1.0, 1.0), velocity=(0.0, 0.0, 1.5))
    with pytest.raises(PlanningError, match='leaves the geofence'):
        plan_flight(PLANNER, fast, GOAL, 15.0, ArrivalRule(), tight)


def test_a_plan_faster_than_the_speed_limit_is_refused():
    fastest = float(np.max(np.linalg.norm(make_plan().states[:, 3:6], axis=1)))
    with pytest.raises(PlanningError, match=r'reaches \d+\.\d+ m/s .* faster than '
                                            r'max_setpoint_speed 0\.8 m/s'):
        plan_flight(PLANNER, START, GOAL, 15.0, ArrivalRule(), FENCE, max_speed=0.8)
    assert plan_flight(PLANNER, START, GOAL, 15.0, ArrivalRule(), FENCE,
                       max_speed=fastest + 1e-6).reached


def _setpoint(position):
    return Setpoint(np.asarray(position, float), np.zeros(3), np.ones(3), 1.0)


@pytest.mark.parametrize('jump', [(0.5, 0.0, 0.0), (-3.0, 4.0, 0.0), (0.0, 0.0, -1e9),
                                  (np.nan, 0.0, 0.0), (np.inf, -np.inf, 0.0)])
def test_the_step_limit_bounds_every_jump_and_never_passes_a_nan(jump):
    limit = StepLimit(max_speed=2.0, period=0.02)  # 4 cm per tick
    previous = _setpoint((1.0, 1.0, 1.0))
    wanted = _setpoint(previous.position + np.array(jump))
    out, limited = limit.apply(wanted, previous)
    assert limited and limit.limited == 1
    assert np.all(np.isfinite(out.position)) and np.all(np.isfinite(out.velocity))
    step = np.linalg.norm(out.position - previous.position)
    assert step <= 0.04 + 1e-12 and np.all(out.acceleration == 0.0)
    if np.all(np.isfinite(jump)):  # towards the wanted point, at the limit speed
        direction = np.array(jump) / np.linalg.norm(jump)
        np.testing.assert_allclose(out.position - previous.position, 0.04 * direction)
        np.testing.assert_allclose(out.velocity, 2.0 * direction)
    # Ticks after a jump close the gap at the limit, and then follow exactly.
    if np.all(np.isfinite(jump)) and np.linalg.norm(jump) < 10:
        for _ in range(int(np.linalg.norm(jump) / 0.04) + 2):
            out, _ = limit.apply(wanted, out)
        np.testing.assert_allclose(out.position, wanted.position)


def test_the_step_limit_leaves_a_plan_untouched():
    plan = make_plan()
    limit = StepLimit(max_speed=float(np.max(np.linalg.norm(plan.states[:, 3:6], axis=1)))
                      * 1.01, period=plan.tau)
    previous = None
    for k in range(len(plan.states) + 25):
        wanted = plan.sample(k * plan.tau)
        out, limited = limit.apply(wanted, previous)
        assert not limited and out is wanted
        previous = out
    with pytest.raises(Exception, match='max_speed > 0'):
        StepLimit(0.0, 0.02)


def test_supervisor_holds_flies_preempts_and_arrives():
    sup = FlightSupervisor()
    assert sup.setpoint(0.0) is None
    sup.set_hold_if_unset((-1.0, -1.0, 1.0))
    np.testing.assert_allclose(sup.setpoint(1.0).position, (-1.0, -1.0, 1.0))
    plan = make_plan()
    first = sup.start(plan, t0=10.0, now=10.01)
    mid = sup.setpoint(12.0)
    np.testing.assert_allclose(mid.position, plan.sample(2.0).position)
    second = sup.start(plan, t0=12.0, now=12.0)
    events = sup.pop_events()
    assert [e.state for e in events] == ['flying', 'aborted', 'flying']
    assert events[1].plan_id == first and second == first + 1
    sup.setpoint(12.0 + plan.duration + 0.01)
    (arrived,) = sup.pop_events()
    assert arrived.state == 'arrived' and arrived.plan_id == second
    np.testing.assert_allclose(sup.setpoint(100.0).position, plan.states[-1, :3])
    sup.refuse(101.0, 'goal frame wrong')
    (refused,) = sup.pop_events()
    assert refused.refused and sup.state == 'arrived'


def test_each_report_of_a_plan_says_how_long_it_took_to_plan():
    plan = make_plan()
    assert 0.0 < plan.planning_s < 10.0
    sup = FlightSupervisor()
    sup.set_hold_if_unset(START[:3])
    assert 'planning_ms' not in sup.status(0.0).to_dict()  # no plan yet
    sup.start(plan, t0=1.0, now=1.0)
    (flying,) = sup.pop_events()
    assert flying.to_dict()['planning_ms'] == round(1e3 * plan.planning_s, 2)
    assert sup.status(2.0, heartbeat=True).to_dict()['planning_ms'] == \
        flying.to_dict()['planning_ms']
    # A plan made otherwise (not by plan_flight) has no planning time to report.
    made = FlightPlan(plan.goal, plan.states, plan.actions, plan.tau, plan.reached)
    sup.start(made, t0=3.0, now=3.0)
    assert all('planning_ms' not in e.to_dict() for e in sup.pop_events()[1:])


def test_a_plan_handed_over_ahead_takes_over_at_its_time_zero():
    sup = FlightSupervisor()
    sup.set_hold_if_unset(START[:3])
    plan = make_plan()
    first = sup.start(plan, t0=5.0, now=5.0)
    sup.pop_events()
    later = plan_flight(PLANNER, plan.states[50], (0.0, 0.0, 1.0), 15.0, ArrivalRule(), FENCE)
    second = sup.start(later, t0=6.0, now=5.9)  # takes over at 6.0
    assert sup.pop_events() == [] and sup.plan_id == first
    np.testing.assert_allclose(sup.setpoint(5.95).position, plan.sample(0.95).position)
    sp = sup.setpoint(6.0)
    assert [e.state for e in sup.pop_events()] == ['aborted', 'flying']
    assert sup.plan_id == second
    np.testing.assert_allclose(sp.position, later.states[0, :3])
    third = sup.start(plan, t0=7.0, now=6.5)
    fourth = sup.start(later, t0=7.2, now=6.6)  # replaces the third before it began
    (dropped,) = sup.pop_events()
    assert dropped.state == 'aborted' and dropped.plan_id == third
    sup.setpoint(7.3)
    assert sup.plan_id == fourth


@pytest.mark.serial  # a real-time loop, timed: not beside another busy worker
def test_delayed_ticks_never_stretch_the_flight():
    """Ticks are delayed at random by up to 2.5 periods: every setpoint is the plan at the
    elapsed time, the phase of the ticks does not drift, and the flight ends on time."""
    plan = make_plan()
    sup = FlightSupervisor()
    sup.set_hold_if_unset(START[:3])
    rng = random.Random(1)
    log, lock = [], threading.Lock()
    t0 = time.monotonic()
    sup.start(plan, t0, t0)

    def tick():
        now = time.monotonic()
        with lock:
            log.append((now, sup.setpoint(now), sup.pop_events()))
        if rng.random() < 0.1:
            time.sleep(rng.uniform(0.0, 0.05))  # a late tick

    stream = FixedRateLoop(0.02, tick)
    stream.start()
    deadline = time.monotonic() + plan.duration + 5.0
    while time.monotonic() < deadline and not any(
            e.state == 'arrived' for _, _, events in log for e in events):
        time.sleep(0.05)
    stream.stop()
    arrivals = [now for now, _, events in log if any(e.state == 'arrived' for e in events)]
    assert arrivals, 'the flight never ended'
    assert arrivals[0] - t0 == pytest.approx(plan.duration, abs=0.02 + 0.06)
    for now, sp, _ in log:
        if now - t0 < plan.duration:
            np.testing.assert_allclose(sp.position, plan.sample(now - t0).position, atol=1e-9)
    starts = np.array([now for now, _, _ in log]) - t0
    phase = np.mod(starts, 0.02)
    on_time = np.minimum(phase, 0.02 - phase) < 0.004
    assert on_time.mean() > 0.6  # most ticks on their 20 ms grid despite the delays
    assert stream.missed > 0  # the long delays really skipped ticks


def test_the_loop_warns_when_more_than_a_tenth_of_its_ticks_were_missed():
    stream = FixedRateLoop(0.02, lambda: None)
    assert stream.rate_warning() is None  # nothing due yet
    stream.ticks, stream.missed = 45, 5  # a tenth: the machine's ordinary jitter
    assert stream.rate_warning() is None
    stream.ticks, stream.missed = 85, 16  # 40 run, 11 missed since the last call
    assert stream.rate_warning() == ('the 50 Hz loop missed 11 of its last 51 ticks: the '
                                     'machine is too busy for it (give this node a core of '
                                     'its own)')
    assert stream.rate_warning() is None  # nothing new since


def test_estimator_recovers_velocity_swing_and_rates():
    est = MocapStateEstimator(window=0.05)
    v = np.array([0.5, -0.2, 0.1])
    omega = np.array([0.3, -0.4])  # rad/s
    for k in range(30):
        t = 100.0 + 0.01 * k
        p = np.array([1.0, 2.0, 1.0]) + v * (t - 100.0)
        eta = np.array([0.05, -0.02]) + omega * (t - 100.0)
        est.add_vehicle(t, p)
        est.add_load(t, p + load_offset(eta, 0.62))
    s = est.state(100.3, timeout=0.1)
    np.testing.assert_allclose(s[3:6], v, atol=1e-9)
    np.testing.assert_allclose(s[6:8], np.array([0.05, -0.02]) + omega * 0.29, atol=1e-9)
    np.testing.assert_allclose(s[8:10], omega, rtol=1e-3)
    with pytest.raises(StateUnavailable, match='stale'):
        est.state(100.5, timeout=0.1)
    assert not est.add_vehicle(100.0, p)  # out of order
    assert not est.add_load(101.0, [np.nan, 0, 0])
    with pytest.raises(StateUnavailable, match='no vehicle pose'):
        MocapStateEstimator().state(0.0, 0.1)


def test_a_late_tick_may_move_as_far_as_the_plan_did_meanwhile():
    limit = StepLimit(max_speed=2.0, period=0.02)
    previous = _setpoint((0.0, 0.0, 1.0))
    wanted = _setpoint((0.07, 0.0, 1.0))  # 3.5 m/s over one period, 1.75 m/s over two
    assert limit.apply(wanted, previous, elapsed=0.02)[1]
    out, limited = limit.apply(wanted, previous, elapsed=0.04)
    assert not limited and out is wanted
    out, limited = limit.apply(_setpoint((5.0, 0.0, 1.0)), previous, elapsed=60.0)
    assert limited and np.linalg.norm(out.position - previous.position) == pytest.approx(2.0)
