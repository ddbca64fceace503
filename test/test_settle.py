"""The terminal settle: the last stretch of a greedy plan flown by a finite-horizon LQR, on
its own model and others, in plans and in the closed loop."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.dynamics.state import make_state, swing_deg
from swingfree_core.errors import ConfigError
from swingfree_core.evaluation.baselines import LinearModel
from swingfree_core.evaluation.experiments import hold
from swingfree_core.flight.closed_loop import ClosedLoopPolicy
from swingfree_core.flight.plan import plan_flight
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.settle import (
    ACTION_SHARE,
    RESTART_SWING_SHARE,
    SETTLE_COST,
    TerminalSettle,
    lqr_gains,
    settle_action,
)
from swingfree_core.planning.settle_run import MAX_KNOCKS
from swingfree_core.resources import params_dir

COUPLED = load_psi_file(params_dir() / 'psi_coupled.yaml')
PAPER = load_psi_file(params_dir() / 'psi_3d.yaml')
OMEGA2 = 9.81 / 0.62


def coupled(budget=8.0, settle=1.2):
    return GreedyPlanner(COUPLED, max_swing_deg=budget, settle_s=settle)


def fly(planner, simulator, start, swing=(0.0, 0.0)):
    result = rollout(planner, simulator, make_state(start, swing=swing)[None])
    states, actions = result.trajectory(0)
    residual = float(np.max(swing_deg(hold(simulator, states[-1]))))
    return result, states, actions, residual


@pytest.mark.parametrize('simulator', [PaperModel(), PendulumModel()], ids=['paper', 'pendulum'])
@pytest.mark.parametrize('start, swing', [((-2, -2, 1), (0, 0)), ((1.5, 0.3, -0.8), (0, 0)),
                                          ((0.2, -1.9, 0.0), (0.1, -0.05)),
                                          ((3.0, 2.5, 1.5), (0, 0)), ((-20, -20, 15), (0, 0))])
def test_the_settle_leaves_next_to_no_swing_and_costs_no_time(simulator, start, swing):
    budget = 15.0 if start[0] == -20 else 8.0
    settled, states, _, residual = fly(coupled(budget), simulator, start, swing)
    plain, _, _, plain_residual = fly(coupled(budget, settle=0.0), simulator, start, swing)
    assert settled.reached[0] and plain.reached[0]
    assert residual <= 0.3, 'the target: at most 0.3 deg left in the hold'
    assert residual < plain_residual
    assert settled.arrival_time[0] <= plain.arrival_time[0] + 0.3
    assert np.linalg.norm(states[-1, :3]) < 0.01


def test_on_its_own_model_the_budget_holds_through_the_settle():
    for start in ((-2, -2, 1), (1.5, 0.3, -0.8), (-0.6, 0.9, 0.4)):
        for budget in (4.0, 8.0):
            planner = coupled(budget)
            result, states, actions, _ = fly(planner, PaperModel(), start)
            amp = np.degrees(ArrivalRule().swing_amplitude(states))
            assert amp.max() <= budget + 0.02  # the settle's check is on the linearized model
            assert np.abs(actions).max() <= 3.0 + 1e-12
            assert planner.budget_exceeded_steps == 0


def test_the_settles_predicted_peaks_are_the_linear_models_response():
    planner = coupled()
    response = planner.settle_response()
    linear = LinearModel(PaperModel())
    rng = np.random.default_rng(3)
    for _ in range(5):
        state = np.concatenate([rng.uniform(-0.2, 0.2, 3), rng.uniform(-0.3, 0.3, 3),
                                rng.uniform(-0.03, 0.03, 2), rng.uniform(-0.1, 0.1, 2)])
        x, peak_a, peak_swing = state, 0.0, 0.0
        for k in range(len(response.gains)):
            a = -response.gains[k] @ x
            peak_a = max(peak_a, float(np.abs(a).max()))
            x = linear.step(x, a)
            peak_swing = max(peak_swing, math.sqrt(x[6] ** 2 + x[7] ** 2
                                                   + (x[8] ** 2 + x[9] ** 2) / OMEGA2))
        np.testing.assert_allclose(response.peaks(state), (peak_a, peak_swing), rtol=1e-9)
        assert np.linalg.norm(x) < 0.03 * np.linalg.norm(state), 'and it ends near rest'


def test_it_hands_over_only_where_the_settle_is_within_the_limits():
    planner = coupled(budget=8.0)
    assert planner.near_goal(make_state((0.03, -0.02, 0.01)))
    assert not planner.near_goal(make_state((1.8, 0.0, 0.0))), 'beyond the radius'
    assert not planner.near_goal(make_state((0.0, 0.0, 0.0), velocity=(3.1, 0, 0)))
    # Inside radius and speed, but stopping it needs more than 3 m/s^2 even in 3.2 s.
    response = planner.settle_response()
    fast = make_state((1.2, 0.0, 0.0), velocity=(2.9, 0.0, 0.0))
    assert response.peaks(fast, 0)[0] > 3.0 and not planner.near_goal(fast)
    # Inside, but the settle would swing the load beyond a tight budget.
    swinging = make_state((0.01, 0.0, 0.0), swing=(0.0, math.radians(0.3)))
    assert coupled(budget=8.0).near_goal(swinging)
    assert math.degrees(response.peaks(swinging, planner.settle_start(swinging))[1]) > 0.4
    assert not coupled(budget=0.25).near_goal(swinging)
    assert not planner.near_goal(make_state((1.5, 0.0, 0.0))), 'more than its longest settle'
    assert not GreedyPlanner(PAPER).near_goal(make_state((0.0, 0.0, 0.0)))


def latest_start_within(response, state, budget_deg, shortest=60):
    """The brute force: every start of the longest settle, from the shortest settle on, within
    the share of the action limits the settle is planned for."""
    for k in range(len(response.gains) - shortest, -1, -1):
        peak_action, peak_swing = response.peaks(state, k)
        if peak_action <= ACTION_SHARE * 3.0 and math.degrees(peak_swing) <= budget_deg:
            return k
    return None


@pytest.mark.parametrize('position, velocity, duration', [
    ((0.02, 0.0, 0.0), (0.0, 0.0, 0.0), 1.2), ((-0.3, 0.2, 0.1), (0.3, -0.2, 0.0), 1.72),
    ((0.5, 0.5, 0.5), (0.0, 0.0, 0.0), 3.14)])
def test_the_settle_is_the_shortest_of_its_durations_within_the_limits(position, velocity,
                                                                     duration):
    """Each settle is the last steps of the longest one; it starts at the step whose rest is
    the shortest duration (settle_s, then a step more at a time) within the action limits
    and the budget, as the linear model predicts them."""
    planner = coupled(budget=8.0)
    response = planner.settle_response()
    steps = len(response.gains)
    assert steps == round((1.2 + 2.0) / 0.02)
    state = make_state(position, velocity=velocity)
    start = planner.settle_start(state)
    assert start == steps - round(duration / 0.02)
    assert start == latest_start_within(response, state, 8.0)
    # The tail of the longest settle is the shorter settle itself.
    np.testing.assert_allclose(response.gains[start:], lqr_gains(
        (steps - start) * 0.02, PaperModel(), SETTLE_COST), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('budget', [3.0, 8.0, 15.0])
def test_the_compiled_search_for_the_shortest_settle_is_the_brute_force(budget):
    """Over states near and far, slow and fast, swinging or not: the same start as trying
    every duration with :meth:`SettleResponse.peaks`, or none where the brute force finds
    none."""
    planner = coupled(budget=budget)
    response = planner.settle_response()
    rng = np.random.default_rng(int(budget))
    found = checked = 0
    for scale in (0.05, 0.3, 1.0):
        for _ in range(40):
            state = np.concatenate([rng.uniform(-1.2, 1.2, 3) * scale,
                                    rng.uniform(-1.5, 1.5, 3) * scale,
                                    rng.uniform(-0.1, 0.1, 2) * scale,
                                    rng.uniform(-0.3, 0.3, 2) * scale])
            if not planner.settle.within_region(state):
                continue
            start = planner.settle_start(state)
            assert start == latest_start_within(response, state, budget)
            found += start is not None
            checked += 1
    assert 20 <= found <= checked - 20, 'many of the states hand over, and many do not'


def on_the_grid(action) -> bool:
    return bool(np.allclose(np.round(np.asarray(action) / 0.05) * 0.05, action, atol=1e-9))


@pytest.mark.parametrize('kick, settle_goes_on', [(0.6, False), (0.02, True)],
                         ids=['knock', 'nudge'])
def test_a_knock_during_the_settle_hands_back_to_the_greedy_law(kick, settle_goes_on):
    """A knock inside the settle (0.6 rad/s, about 9 deg more amplitude) puts the rest of it
    beyond the budget: the greedy law takes over at once (its actions are on the grid, the
    settle's are not), brings the load back, and a second settle ends the plan. A nudge
    (0.02 rad/s) leaves the settle on its course."""
    class Knocked(PaperModel):
        steps = 0

        def step(self, states, actions):
            nxt = super().step(states, actions)
            self.steps += 1
            if self.steps == 175:
                nxt = np.array(nxt, float)
                nxt[..., 9] += kick  # rad/s
            return nxt

    planner = coupled(budget=8.0)
    simulator = Knocked()
    result = rollout(planner, simulator, make_state((-2, -2, 1))[None])
    states, actions = result.trajectory(0)
    assert not on_the_grid(actions[174]), 'the knock falls inside the settle'
    assert on_the_grid(actions[175]) != settle_goes_on
    assert result.reached[0]
    assert float(np.max(swing_deg(hold(simulator, states[-1])))) <= 0.3
    amp = np.degrees(ArrivalRule().swing_amplitude(states[176:]))
    assert amp.max() <= np.degrees(ArrivalRule().swing_amplitude(states[175])) + 0.5


@pytest.mark.parametrize('budget', [8.0, 12.0])
def test_after_a_knock_a_new_settle_waits_until_the_swing_is_damped(budget):
    """A knock that ends a settle leaves the greedy law in charge until the swing amplitude
    is within RESTART_SWING_SHARE of the budget, even where a settle would hand over; then
    the next settle starts as before. A fresh flight is not held back."""
    planner = coupled(budget=budget)
    run = planner.settle_run()
    near = make_state((0.3, -0.2, 0.1), velocity=(-0.2, 0.1, 0.0))
    assert run.step(near, 0) is not None
    knocked = near.copy()
    knocked[9] += 1.5  # rad/s: about 22 deg more amplitude
    assert run.step(knocked, 1) is None, 'the knock ends the settle'
    cap = math.radians(budget)
    for share, waits in ((0.35, True), (0.25, False)):
        state = make_state((0.3, 0.0, 0.0), swing=(0.0, share * cap))
        assert planner.settle_start(state) is not None, 'a settle would hand over here'
        assert (run.step(state, 2) is None) == waits
        assert planner.settle_run().step(state, 0) is not None, 'a fresh flight starts'
    assert RESTART_SWING_SHARE == 0.3


@pytest.mark.parametrize('budget', [8.0, 12.0])
def test_after_two_knocked_settles_the_greedy_law_flies_the_rest(budget):
    """Each knock ends a settle; after MAX_KNOCKS of them no settle starts again, however
    damped the swing, until the flight is over: a fresh flight starts one at once."""
    planner = coupled(budget=budget)
    run = planner.settle_run()
    near = make_state((0.3, -0.2, 0.1), velocity=(-0.2, 0.1, 0.0))
    calm = make_state((0.3, 0.0, 0.0), swing=(0.0, 0.1 * math.radians(budget)))
    assert planner.settle_start(calm) is not None, 'a settle would hand over here'
    t = 0
    for knock in range(MAX_KNOCKS):
        assert run.step(near if knock == 0 else calm, t) is not None, f'settle {knock + 1}'
        knocked = (near if knock == 0 else calm).copy()
        knocked[9] += 1.5  # rad/s: about 22 deg more amplitude
        assert run.step(knocked, t + 1) is None, 'the knock ends it'
        t += 2
    for k in range(5):  # damped well below RESTART_SWING_SHARE: still the greedy law
        assert run.step(calm, t + k) is None
    assert planner.settle_run().step(calm, 0) is not None
    assert MAX_KNOCKS == 2


def test_many_starts_give_each_start_its_own_plan():
    starts = np.array([make_state(p) for p in ((-2, -2, 1), (1.0, 0.5, -0.5), (0.05, 0, 0))])
    together = rollout(coupled(), PaperModel(), starts)
    for n, start in enumerate(starts):
        alone = rollout(coupled(), PaperModel(), start[None])
        assert together.steps[n] == alone.steps[0]
        np.testing.assert_array_equal(together.trajectory(n)[0], alone.trajectory(0)[0])


def test_the_closed_loop_on_the_model_flies_the_settled_plan_exactly():
    planner = coupled()
    goal = np.array([0.0, 0.0, 1.0])
    start = make_state((-1.0, 0.5, 1.4), swing=(0.05, -0.03))
    plan = plan_flight(planner, start, goal, 15.0, ArrivalRule())
    policy = ClosedLoopPolicy(coupled(), goal, start[:3], start[3:6], ArrivalRule(),
                              feedback_gain=1.0)
    swing = start[6:10]
    arrived = []
    for k in range(len(plan.actions)):
        tick = policy.tick(k * plan.tau, swing)
        np.testing.assert_allclose(tick.setpoint.acceleration, plan.actions[k], atol=1e-9)
        arrived.append(tick.arrived)
        swing = policy.model_swing(swing, tick.setpoint.acceleration)
    end = policy.tick(len(plan.actions) * plan.tau, swing)
    assert end.arrived and not any(arrived[-40:]), 'arrival counts once the settle has ended'
    assert np.linalg.norm(end.setpoint.position - goal) < 0.01


@pytest.mark.parametrize('bad', [-0.5, float('nan'), 6.0])
def test_a_bad_settle_is_refused(bad):
    with pytest.raises(ConfigError, match=r'settle_s must be a number in \[0, 5\] s'):
        GreedyPlanner(COUPLED, settle_s=bad)


def test_the_settle_action_is_clipped_to_the_action_limits():
    gains = TerminalSettle(1.0).response(PaperModel()).gains
    a = settle_action(gains, 0, make_state((0.0, 0.0, 0.0), velocity=(5.0, -5.0, 0.0)))
    assert np.abs(a).max() == 3.0


def test_in_the_closed_loop_a_knock_ends_the_settle_and_a_new_one_follows():
    planner = coupled()
    goal = np.array([0.0, 0.0, 1.0])
    start = make_state((-2.0, -2.0, 1.0))
    policy = ClosedLoopPolicy(planner, goal, start[:3], start[3:6], ArrivalRule(),
                              feedback_gain=1.0)
    swing, actions, knocked_at = start[6:10], [], None
    for k in range(600):
        tick = policy.tick(k * 0.02, swing)
        actions.append(tick.setpoint.acceleration)
        if knocked_at is None and k > 0 and not on_the_grid(actions[-1]):
            knocked_at = k + 10  # ten ticks into the settle
        swing = policy.model_swing(swing, tick.setpoint.acceleration)
        if k == knocked_at:
            swing = swing + np.array([0.0, 0.0, 0.0, 0.6])
        if tick.arrived and knocked_at is not None and k > knocked_at:
            break
    assert knocked_at is not None and on_the_grid(actions[knocked_at + 1])
    assert any(not on_the_grid(a) for a in actions[knocked_at + 2:]), 'a second settle'
    assert tick.arrived and np.linalg.norm(tick.setpoint.position - goal) < 0.01


class KickedAt(PaperModel):
    """The paper model with the load's rate kicked [rad/s] after the given steps."""

    def __init__(self, kicks: dict[int, tuple[int, float]]) -> None:
        super().__init__()
        self.kicks, self.steps = kicks, 0

    def step(self, states, actions):
        nxt = np.array(super().step(states, actions), float)
        self.steps += 1
        if self.steps in self.kicks:
            component, rate = self.kicks[self.steps]
            nxt[..., component] += rate
        return nxt


def settle_end(planner, start) -> int:
    """The number of steps to the end of the settle of an undisturbed plan from ``start``."""
    _, _, actions, _ = fly(planner, PaperModel(), start)
    assert not on_the_grid(actions[-1])
    return len(actions)


@pytest.mark.parametrize('start, budget, component, rate', [
    ((-2, -2, 1), 8.0, 9, 0.1), ((1.5, 0.3, -0.8), 4.0, 8, -0.07),
    ((-20, -20, 15), 15.0, 9, 0.12)])
def test_a_settle_that_ends_short_of_arrival_hands_the_rest_to_the_greedy_law(
        start, budget, component, rate):
    """Where the settle's last step leaves more swing than the arrival rule allows (here a
    kick of 0.07-0.12 rad/s, 1.0-1.7 deg of amplitude), the greedy law goes on at the goal
    and the plan arrives on the first step that meets the rule; no new settle (its actions
    are off the grid) starts while the state stays near. Starting one cost a whole 1.2 s."""
    end = settle_end(coupled(budget), start)
    simulator = KickedAt({end: (component, rate)})
    result, states, actions, _ = fly(coupled(budget), simulator, start)
    assert math.degrees(ArrivalRule().swing_amplitude(states[end])) > 1.0
    assert result.reached[0]
    after = actions[end:]
    assert len(after) and all(on_the_grid(a) for a in after)
    assert len(after) * 0.02 < 0.8, 'well within the shortest settle'
    assert ArrivalRule().arrived_one(states[-1].tolist())


def test_after_a_settle_has_ended_leaving_the_near_region_lets_a_new_one_start():
    """A shove at the goal after the settle has ended (2 m/s, out of the 1.75 m region before
    the greedy law turns it back) is a new approach: it ends with a settle again."""
    start = (-2, -2, 1)
    end = settle_end(coupled(), start)
    simulator = KickedAt({end: (9, 0.1), end + 1: (3, 4.0)})
    result, states, actions, residual = fly(coupled(), simulator, start)
    assert result.reached[0]
    out = np.flatnonzero(np.linalg.norm(states[end:, :3], axis=1) > 1.75)
    assert len(out), 'the shove takes it out of the near region'
    assert not on_the_grid(actions[-1]), 'the plan ends with a settle again'
    assert residual <= 0.3


def test_in_the_closed_loop_a_settle_that_ends_short_of_arrival_hands_over_too():
    """The closed loop keeps its settles as plans do (one :class:`SettleRun`): after a settle
    that ends with 1.4 deg left, the greedy law at the goal, on the grid, until arrival."""
    planner = coupled()
    goal = np.array([0.0, 0.0, 1.0])
    start = make_state((-2.0, -2.0, 2.0))  # (-2,-2,1) from the goal
    end = settle_end(coupled(), (-2, -2, 1))
    policy = ClosedLoopPolicy(planner, goal, start[:3], start[3:6], ArrivalRule(),
                              feedback_gain=1.0)
    swing, actions = start[6:10], []
    for k in range(end + 100):
        tick = policy.tick(k * 0.02, swing)
        actions.append(tick.setpoint.acceleration)
        if tick.arrived:
            break
        swing = policy.model_swing(swing, tick.setpoint.acceleration)
        if k == end - 1:
            swing = swing + np.array([0.0, 0.0, 0.0, 0.1])
    assert tick.arrived and end < k < end + 40
    assert not on_the_grid(actions[end - 1]) and all(on_the_grid(a) for a in actions[end:])
