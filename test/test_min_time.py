"""The minimum-time approach: its reference on the linearized model (rest at the goal, within
the limits and the budget, and no shorter one exists), flown on the planning models, in
plans, against DP, after a knock, and in the closed loop."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.dynamics.planning_models import make_planning_model
from swingfree_core.dynamics.state import make_state, swing_deg
from swingfree_core.errors import ConfigError
from swingfree_core.evaluation.baselines import dp_lqr, execute
from swingfree_core.evaluation.experiments import hold
from swingfree_core.flight.closed_loop import ClosedLoopPolicy
from swingfree_core.flight.closed_loop_flight import ClosedLoopFlight
from swingfree_core.flight.plan import Setpoint
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.min_time import (
    FIRST_MARGIN,
    REFERENCE_TRIES,
    RESHARE_AIM,
    SLACK_STEPS,
    AxisProgram,
    Linearization,
    _plan,
    _solve_all,
    axis_split,
    flown_peak,
    min_time_reference,
)
from swingfree_core.planning.min_time_search import (
    AXES,
    MODEL_TRIES,
    guess_steps,
    least_steps,
    stopping_time,
)
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.settle import ACTION_SHARE, TerminalSettle
from swingfree_core.planning.tracked_flight import knocked
from swingfree_core.resources import params_dir

COUPLED = load_psi_file(params_dir() / 'psi_coupled.yaml')
OMEGA = math.sqrt(9.81 / 0.62)
LIMIT = ACTION_SHARE * 3.0
# position [m], swing [deg], velocity [m/s]; the last two also swing at 0.05 rad/s.
STARTS = [((-2, -2, 1), (0, 0), (0, 0, 0)), ((1.5, 0.3, -0.8), (0, 0), (0, 0, 0)),
          ((0.2, -1.9, 0.0), (2.0, -1.0), (0, 0, 0)), ((3.0, 2.5, 1.5), (0, 0), (0.5, -0.4, 0)),
          ((-0.6, 0.9, 0.4), (-1.5, 0.5), (-0.3, 0.2, 0.1))]


def reference_for(start, swing, velocity, budget_deg, model=None):
    model = model or PaperModel()
    gains = TerminalSettle(1.2, min_time_s=6.0).min_time_response(model).gains
    lin = Linearization.of(model)
    rate = (0.05, -0.05) if any(swing) else (0.0, 0.0)
    state = make_state(start, velocity=velocity, swing=np.radians(swing), swing_rate=rate)
    return state, min_time_reference(state, math.radians(budget_deg), model, lin, gains,
                                     LIMIT), gains, lin


def amplitude_deg(states):
    return np.degrees(np.sqrt(np.sum(states[:, 6:8] ** 2, axis=1)
                              + np.sum(states[:, 8:10] ** 2, axis=1) / OMEGA ** 2))


@pytest.mark.parametrize('start, swing, velocity', STARTS)
@pytest.mark.parametrize('budget', [12.0, 8.0, 5.0])
def test_the_reference_rests_at_the_goal_within_the_limits_and_the_budget(start, swing,
                                                                          velocity, budget):
    state, ref, _, lin = reference_for(start, swing, velocity, budget)
    assert ref is not None
    x = state.copy()
    for k, a in enumerate(ref.actions):  # the actions, replayed, give the states
        x = (lin.A + a[2] * lin.dA) @ x + lin.B @ a
        np.testing.assert_allclose(x, ref.states[k + 1], atol=1e-6)
    np.testing.assert_allclose(ref.states[-1], 0.0, atol=1e-6)
    assert np.max(np.abs(ref.actions)) <= LIMIT + 1e-6
    assert np.max(amplitude_deg(ref.states[1:])) <= budget + 1e-6


@pytest.mark.parametrize('start, swing, velocity', STARTS[:3])
def test_no_shorter_flight_is_feasible(start, swing, velocity):
    """The search's claim: one step short of the least it finds, no flight to rest within
    its share of the budget is feasible for some axis even with the amplitude asked at the
    knots only, so none is asked at every step either; at the least that relaxation is
    feasible, and the reference is SLACK_STEPS longer, or the first a step apart after that
    the whole program is feasible at."""
    state, ref, gains, lin = reference_for(start, swing, velocity, 8.0)
    assert ref.planned_swing <= math.radians(8.0)
    split = axis_split(state, ref.planned_swing, OMEGA)
    axes = [AxisProgram(lin.A[np.ix_(list(i), list(i))], lin.dA[np.ix_(list(i), list(i))],
                        lin.B[list(i), u], state[list(i)], amp, LIMIT, OMEGA)
            for (i, u), amp in zip(AXES, (*split, None))]
    least, planned = _plan(lin, state, split, len(gains), LIMIT, OMEGA, 0.02)
    assert planned.steps == ref.steps
    np.testing.assert_allclose(planned.actions, ref.actions, atol=1e-6)
    assert _solve_all(axes, least, knots_only=True) is not None
    assert _solve_all(axes, least - 1, knots_only=True) is None
    assert _solve_all(axes, least - 1) is None
    assert least + SLACK_STEPS <= ref.steps < least + SLACK_STEPS + REFERENCE_TRIES
    for shorter in range(least + SLACK_STEPS, ref.steps):
        assert _solve_all(axes, shorter) is None


def synthetic_excess(shape: str, least: int, fixed: float):
    """An excess whose least number of steps within the share is ``least``, and the tries
    asked of it."""
    root = least - 0.5
    shapes = {
        'model': lambda n: ((root - fixed) / (n - fixed)) ** 2 - 1.0 if n > fixed else math.inf,
        'linear': lambda n: 0.01 * (root - n),
        'steep': lambda n: 10.0 * (root - n),
        'flat': lambda n: 1e-9 * (root - n),
        'reach': lambda n: math.inf if n < least - 3 else 0.5 * (root - n),
    }
    tries: list[int] = []

    def excess(n: int) -> float:
        tries.append(n)
        return shapes[shape](n)
    return excess, tries


@pytest.mark.parametrize('shape', ['model', 'linear', 'steep', 'flat', 'reach'])
@pytest.mark.parametrize('least, fixed', [(1, 0.0), (2, 0.0), (37, 10.0), (432, 31.0),
                                          (600, 31.0)])
@pytest.mark.parametrize('offset', [-40, -4, -1, 0, 1, 9, 60])
def test_the_search_finds_the_least_whatever_the_excess_looks_like(shape, least, fixed,
                                                                   offset):
    """The least it returns is within the share and one step short is not, from any guess,
    however far the prediction from the excess is off; None where the longest is short."""
    excess, tries = synthetic_excess(shape, least, fixed)
    found = least_steps(excess, 600, 0, least + offset, fixed)
    assert found == least
    assert excess(found) <= 0.0 and (found == 1 or excess(found - 1) > 0.0)
    assert len(tries) - 2 <= MODEL_TRIES + 2 * math.ceil(math.log2(600))  # gallop, bisection
    if shape == 'model' and abs(offset) <= 9:
        assert len(tries) - 2 <= 3  # a try, one at the predicted least, one a step below
    excess, _ = synthetic_excess(shape, least, fixed)
    assert least_steps(excess, least - 1, 0, least + offset, fixed) is None if least > 1 \
        else True
    excess, _ = synthetic_excess(shape, least, fixed)  # from a known infeasible floor
    assert least_steps(excess, 600, least - 1, least + offset, fixed) == least


@pytest.mark.parametrize('p, v', [(2.0, 0.0), (-3.0, 0.0), (0.0, 1.5), (0.0, -1.5), (1.0, 2.0),
                                  (1.0, -2.0), (-0.5, 3.0), (4.0, -0.7), (-2.0, 2.0)])
def test_the_stopping_time_is_the_bang_bang_time_to_rest(p, v):
    accel = 1.7
    t = stopping_time(p, v, accel)
    assert stopping_time(-p, -v, accel) == pytest.approx(t)  # mirror image
    # Bang-bang: full acceleration away from where the switching curve puts the goal, then
    # full the other way; it must come to rest exactly at zero at t, switching in [0, t].
    side = -1.0 if p + v * abs(v) / (2 * accel) >= 0 else 1.0
    t1 = (t - side * v / accel) / 2
    assert -1e-9 <= t1 <= t + 1e-9
    v1 = v + side * accel * t1
    p1 = p + v * t1 + side * accel * t1 ** 2 / 2
    t2 = t - t1
    assert v1 - side * accel * t2 == pytest.approx(0.0, abs=1e-9)
    assert p1 + v1 * t2 - side * accel * t2 ** 2 / 2 == pytest.approx(0.0, abs=1e-9)
    if p > 0 and v == 0:
        assert t == pytest.approx(2 * math.sqrt(p / accel))
    if p == 0:
        assert t == pytest.approx((1 + math.sqrt(2)) * abs(v) / accel)


@pytest.mark.parametrize('start, swing, velocity', STARTS)
@pytest.mark.parametrize('budget', [12.0, 5.0])
def test_the_first_guess_of_the_search_is_near_the_least(start, swing, velocity, budget):
    """The guess decides only the cost, not the result; a broken one would show here."""
    state, ref, gains, lin = reference_for(start, swing, velocity, budget)
    split = axis_split(state, ref.planned_swing, OMEGA)
    least, _ = _plan(lin, state, split, len(gains), LIMIT, OMEGA, 0.02)
    assert abs(guess_steps(state, split, 0.02, OMEGA, LIMIT) - least) <= 0.08 * least


def test_the_budget_is_shared_so_the_whole_amplitude_keeps_it():
    state = make_state((3.0, -1.0, 0.5), swing=np.radians((1.0, 2.0)))
    bx, by = axis_split(state, math.radians(10.0), OMEGA)
    assert math.hypot(bx, by) == pytest.approx(math.radians(10.0))
    assert bx > math.hypot(state[7], state[9] / OMEGA) and by > math.hypot(state[6], 0.0)
    assert bx > by  # most of the way is along x
    assert axis_split(make_state((1, 1, 0), swing=np.radians((8.0, 8.0))), math.radians(10.0),
                      OMEGA) is None


@pytest.mark.parametrize('planning_model', ['paper', 'pendulum'])
@pytest.mark.parametrize('start, swing, velocity', STARTS)
def test_flown_on_the_planning_model_the_budget_holds(planning_model, start, swing, velocity):
    model = make_planning_model(planning_model)
    state, ref, gains, _ = reference_for(start, swing, velocity, 10.0, model)
    assert ref is not None
    assert math.degrees(flown_peak(ref, model, gains, state)) <= 10.0


@pytest.mark.parametrize('planning_model, start, broken', [
    ('paper', (-20, -20, 15), True), ('paper', (0.4, 13.5, -10.7), True),
    ('paper', (-12, 9, 3), True), ('pendulum', (-14.2, 7.6, 1.1), True),
    ('pendulum', (0.4, 13.5, -10.7), False), ('paper', (15, -3, 0), False)])
def test_a_flight_beyond_the_budget_is_solved_again_at_its_length(planning_model, start,
                                                                   broken):
    """Under 15 deg the first share's flight breaks the budget on the planning model from
    some far starts (0.02-0.22%): the reference keeps the first plan's length, for a share
    smaller in proportion, and then holds the budget with no more than 0.2% to spare."""
    model = make_planning_model(planning_model)
    gains = TerminalSettle(1.2, min_time_s=12.0).min_time_response(model).gains
    lin, budget = Linearization.of(model), math.radians(15.0)
    state = make_state(start)
    split = axis_split(state, FIRST_MARGIN * budget, OMEGA)
    _, first = _plan(lin, state, split, len(gains), LIMIT, OMEGA, model.tau)
    first_flown = flown_peak(first, model, gains, state)
    assert (first_flown > budget) == broken
    ref = min_time_reference(state, budget, model, lin, gains, LIMIT)
    assert ref.steps == first.steps
    flown = flown_peak(ref, model, gains, state)
    assert flown <= budget
    if broken:
        assert ref.planned_swing < first.planned_swing
        assert ref.planned_swing == pytest.approx(
            first.planned_swing * RESHARE_AIM * budget / first_flown, rel=1e-9)
        assert flown >= 0.998 * budget
        assert np.max(np.abs(ref.actions)) <= LIMIT + 1e-6
        np.testing.assert_allclose(ref.states[-1], 0.0, atol=1e-6)
    else:
        assert ref.planned_swing == first.planned_swing


@pytest.mark.parametrize('start', [(-2, -2, 1), (2.5, -1.0, -0.5), (0.0, 3.0, 1.0)])
@pytest.mark.parametrize('budget', [12.0, 8.0, 5.0])
def test_dp_flown_as_long_swings_more(start, budget):
    """Against DP at the reference's own duration, from the same start, on the paper model:
    the reference, flown, keeps the budget; DP's largest angle is beyond both."""
    model = PaperModel()
    state, ref, gains, _ = reference_for(start, (0, 0), (0, 0, 0), budget)
    flown = math.degrees(flown_peak(ref, model, gains, state))
    dp_states, _ = execute(dp_lqr(ref.steps * model.tau, model), model, state)
    assert flown <= budget < np.max(swing_deg(dp_states))


def planner(budget, planning_model='paper', min_time=6.0):
    return GreedyPlanner(COUPLED, model=make_planning_model(planning_model),
                         max_swing_deg=budget, settle_s=1.2, min_time_s=min_time)


@pytest.mark.parametrize('simulator', [PaperModel(), PendulumModel()], ids=['paper', 'pendulum'])
@pytest.mark.parametrize('start', [(-2, -2, 1), (1.0, -0.5, 0.8), (4.5, 4.2, 4.8)])
@pytest.mark.parametrize('budget', [10.0, 6.0])
def test_plans_follow_it_and_arrive_sooner_within_the_budget(simulator, start, budget):
    """Planned with the simulator's own equations (the paper's, or the pendulum's)."""
    state = make_state(start)[None]
    fast = rollout(planner(budget, simulator.name), simulator, state)
    greedy = rollout(planner(budget, simulator.name, min_time=0.0), simulator, state)
    assert fast.reached[0] and greedy.reached[0]
    assert fast.references[0] is not None
    assert fast.arrival_time[0] < greedy.arrival_time[0]
    assert fast.max_swing_deg()[0] <= budget
    states, _ = fast.trajectory(0)
    # The target, 0.3 deg, is from (-2,-2,1); elsewhere on the pendulum model up to 0.33 deg
    # was measured (docs/method.md).
    limit = 0.3 if start == (-2, -2, 1) or simulator.name == 'paper' else 0.35
    assert np.max(swing_deg(hold(simulator, states[-1]))) <= limit


def test_beyond_its_reach_the_greedy_approach_flies():
    """From (-20,-20,15) no reference is within 6 s: the plan is the greedy plan."""
    state = make_state((-20, -20, 15))[None]
    fast = rollout(planner(15.0), PaperModel(), state)
    greedy = rollout(planner(15.0, min_time=0.0), PaperModel(), state)
    np.testing.assert_array_equal(fast.states, greedy.states)


@pytest.mark.parametrize('simulator, start, budget', [
    (PaperModel(), (-20, -20, 15), 15.0), (PendulumModel(), (-20, -20, 15), 10.0),
    (PaperModel(), (18, -15, -10), 8.0)], ids=['paper-15deg', 'pendulum-10deg', 'paper-8deg'])
def test_with_a_12_s_reach_far_starts_fly_it_and_beat_dp_at_their_time(simulator, start,
                                                                        budget):
    """With ``min_time_s: 12`` the far starts are within reach: planned with the simulator's
    own equations, the plan follows a reference, keeps the budget, arrives sooner than the
    greedy plan, and DP flown as long from the same start swings more."""
    state = make_state(start)[None]
    fast = rollout(planner(budget, simulator.name, min_time=12.0), simulator, state)
    greedy = rollout(planner(budget, simulator.name, min_time=0.0), simulator, state)
    assert fast.reached[0] and fast.references[0] is not None
    assert fast.max_swing_deg()[0] <= budget
    assert fast.arrival_time[0] < greedy.arrival_time[0]
    dp_states, _ = execute(dp_lqr(fast.arrival_time[0], simulator), simulator, state[0])
    assert np.max(swing_deg(dp_states)) > budget


@pytest.mark.parametrize('model', [PaperModel(), make_planning_model('pendulum')],
                         ids=['paper', 'pendulum'])
def test_the_knock_checks_bound_is_never_below_its_prediction(model):
    """The knock check decides on a bound first (the reference's largest swing ahead plus
    the tail's largest column norms times the deviation); it may only skip the prediction
    where that is within the limit too: the bound is never below the predicted peak."""
    response = TerminalSettle(1.2, min_time_s=6.0).min_time_response(model)
    state, ref, _, _ = reference_for((3.0, 2.5, 1.5), (0, 0), (0.5, -0.4, 0), 8.0, model)
    rng = np.random.default_rng(3)
    scales = np.array([0.05, 0.05, 0.05, 0.1, 0.1, 0.1, 0.01, 0.01, 0.05, 0.05])
    decided = []
    for j in rng.integers(0, ref.steps - 1, 60):
        k = len(response.gains) - ref.steps + j
        for size in (1e-3, 1e-1, 1.0, 5.0):
            deviation = size * scales * rng.standard_normal(10)
            bound = ref.tail_peaks[j] + response.swing_tail_columns[k] @ np.abs(deviation)
            # The prediction: the reference's swing after step j plus the LQR's answer.
            peak = np.max(np.linalg.norm(ref.swings[j + 1:] + response.swing_tails[k] @ deviation,
                                         axis=1))
            assert bound >= peak * (1.0 - 1e-12), (j, size, bound, peak)
            limit = math.radians(8.0 + 1.0)  # the check's limit
            decided.append(bound < limit)
            # The check itself (compiled, a bound first) decides as the prediction does.
            assert knocked(ref.states[j] + deviation, j, k, ref.states, ref.swings,
                           ref.tail_peaks, response, math.radians(8.0)) == (peak > limit)
    assert any(decided) and not all(decided)  # both: the bound decides, or the prediction
    assert ref.tail_peaks[-1] == 0.0
    assert ref.tail_peaks[0] == pytest.approx(np.max(np.linalg.norm(ref.swings[1:], axis=1)))


def test_a_knock_hands_over_to_the_greedy_law_which_still_arrives():
    """A 40 deg/s knock one second into the reference: the rest of it would swing beyond the
    budget, so the greedy law takes over under the budget, and a settle ends the flight."""
    model = PaperModel()
    run = planner(8.0).settle_run()
    state = make_state((-2, -2, 1))
    knocked_at, followed = None, []
    for k in range(750):
        if k == 50:
            state = state.copy()
            state[9] += math.radians(40.0)
            knocked_at = k
        j = run.step(state, k)
        followed.append(run.reference is not None)
        if j is None:
            action = planner(8.0).grid.values(planner(8.0).action_index_one(state))
        else:
            action = run.action(j, state)
        state = model.step(state, action)
        if j is None and ArrivalRule().arrived_one(state.tolist()) and k > knocked_at:
            break
    assert all(followed[:50]) and not any(followed[50:])
    assert k < 749, 'arrived'


def test_the_closed_loop_flies_its_plans_reference_and_no_tick_plans_one():
    p = planner(8.0)
    goal = np.zeros(3)
    model, swing, t = PaperModel(), np.zeros(4), 0.0
    plan = rollout(p, model, make_state((-2, -2, 1))[None])
    assert plan.references[0] is not None
    alone = ClosedLoopPolicy(p, goal, (-2.0, -2.0, 1.0), np.zeros(3), ArrivalRule())
    alone.tick(0.0, swing)
    assert alone._settles.reference is None, "without the plan's reference: none"
    loop = ClosedLoopPolicy(p, goal, (-2.0, -2.0, 1.0), np.zeros(3), ArrivalRule(),
                            feedback_gain=1.0, reference=plan.references[0])
    for _ in range(400):
        result = loop.tick(t, swing)
        nxt = model.step(result.state, result.setpoint.acceleration)
        swing = np.concatenate([nxt[6:8], nxt[8:10]])
        t += model.tau
        if loop.arrived_at is not None:
            break
    assert loop.arrived_at == pytest.approx(plan.arrival_time[0], abs=0.03)


@pytest.mark.parametrize('kwargs, message', [
    ({'min_time_s': 6.0, 'settle_s': 0.0}, 'needs a terminal settle'),
    ({'min_time_s': -1.0, 'settle_s': 1.2}, 'min_time_s must be'),
    ({'min_time_s': float('nan'), 'settle_s': 1.2}, 'min_time_s must be'),
    ({'min_time_s': 12.5, 'settle_s': 1.2}, 'min_time_s must be')])
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        GreedyPlanner(COUPLED, max_swing_deg=8.0, **kwargs)


def test_a_replan_predicts_the_start_from_the_reference_under_way():
    """The node plans a new waypoint from where the flying closed loop will be when the new
    plan takes over; while a reference flies, that is where the reference's tracking goes,
    not where a fresh greedy law would."""
    p = planner(8.0)
    start = (-2.0, -2.0, 1.0)
    plan = rollout(p, PaperModel(), make_state(start)[None])
    flight = ClosedLoopFlight(p, None, 30.0, 0.62, 0.4)
    flight.start(np.zeros(3), 0.0, 1, ArrivalRule(), plan.references[0])
    origin = Setpoint(np.array(start), np.zeros(3), np.zeros(3), 0.0)
    swing, t, tau = np.zeros(4), 0.0, p.model.tau
    for _ in range(50):
        tick = flight.tick(t, origin, swing, 0.62)
        swing = flight.policy.model_swing(swing, tick.setpoint.acceleration)
        t += tau
    predicted = flight.predicted_start(t, t + 0.5, swing)
    for _ in range(26):
        tick = flight.tick(t, origin, swing, 0.62)
        swing = flight.policy.model_swing(swing, tick.setpoint.acceleration)
        t += tau
    assert flight.policy._settles.reference is not None
    np.testing.assert_allclose(predicted[:3], tick.setpoint.position, atol=1e-9)
