"""The compiled tracked flight: the same flight, knock and swing peak as stepping the
settles in Python, on both planning models, for minimum-time references and LQR settles."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel
from swingfree_core.dynamics.planning_models import PendulumStepModel, make_planning_model
from swingfree_core.dynamics.state import LoadParams, make_state
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.min_time import Linearization, flown_peak, min_time_reference
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.settle import ACTION_SHARE, TerminalSettle
from swingfree_core.planning.settle_run import SettleRun
from swingfree_core.planning.tracked_flight import compiled_kind, fly_tracked
from swingfree_core.resources import params_dir

COUPLED = load_psi_file(params_dir() / 'psi_coupled.yaml')


class SteppedPaper(PaperModel):
    """The paper model without a compiled step: callers step it in Python."""


class SteppedPendulumStep(PendulumStepModel):
    """The pendulum planning model without a compiled step."""


STEPPED = {'paper': SteppedPaper, 'pendulum': SteppedPendulumStep}


def python_flight(run: SettleRun, model, state, until: int):
    """Step ``run`` in Python from ``state``, as a plan would, for as long as its first
    settle (or reference) flies, at most ``until`` steps: the states flown, and whether the
    settle ran to its end (else a knock ended it)."""
    states, x, first, last = [], np.asarray(state, float), None, None
    for n in range(until):
        k = run.step(x, n)
        if k is None or (first is not None and k != first + n):
            break
        if first is None:
            first, last = k, run.last_step
        x = model.step(x, run.action(k, x))
        states.append(x)
    return np.array(states), first is not None and len(states) == last - first + 1


def test_only_the_two_planning_models_are_compiled():
    assert compiled_kind(PaperModel()) is not None
    assert compiled_kind(PendulumStepModel()) is not None
    assert compiled_kind(PaperModel()) != compiled_kind(PendulumStepModel())
    assert compiled_kind(SteppedPaper()) is None
    with pytest.raises(ValueError, match='no compiled step'):
        fly_tracked(SteppedPaper(), np.zeros(10), np.zeros((1, 3)), np.zeros((2, 10)),
                    np.zeros((1, 3, 10)), 0, 0, 1, 1.0)


@pytest.mark.parametrize('name', ['paper', 'pendulum'])
@pytest.mark.parametrize('start, budget', [((-2, -2, 1), 10.0), ((6.0, -3.5, 2.0), 6.0),
                                           ((-12.0, 4.0, -5.0), 15.0)])
def test_the_flown_peak_is_the_python_flights(name, start, budget):
    model = make_planning_model(name)
    gains = TerminalSettle(1.2, min_time_s=12.0).min_time_response(model).gains
    state = make_state(start, velocity=(0.3, -0.2, 0.0), swing=(0.02, -0.01))
    ref = min_time_reference(state, math.radians(budget), model, Linearization.of(model),
                             gains, ACTION_SHARE * 3.0)
    assert ref is not None
    compiled = flown_peak(ref, model, gains, state)
    stepped = flown_peak(ref, STEPPED[name](), gains, state)
    assert compiled == pytest.approx(stepped, rel=1e-12)
    assert 0.5 * math.radians(budget) < compiled <= math.radians(budget)


@pytest.mark.parametrize('name', ['paper', 'pendulum'])
@pytest.mark.parametrize('cable', [0.62, 1.3, 0.3])
@pytest.mark.parametrize('min_time', [12.0, 0.0])
def test_a_settle_flies_and_is_knocked_where_the_python_steps_are(name, cable, min_time):
    """Planned for a 0.62 m cable and flown on another, the flight leaves the reference
    (a knock, somewhere); on the planned cable it flies to the step before its last."""
    planning = make_planning_model(name)
    flown_on = type(planning)(LoadParams(cable_length=cable))
    settle = TerminalSettle(1.2, min_time_s=min_time)
    start = (make_state((-3.0, 1.5, 0.5), velocity=(0.4, 0.0, 0.0)) if min_time
             else make_state((0.3, -0.2, 0.1), velocity=(0.1, 0.05, 0.0)))

    def run() -> SettleRun:
        return SettleRun(settle, settle.response(planning), 10.0, planning)

    expected, to_end = python_flight(run(), STEPPED[name](flown_on.load), start, 2000)
    compiled_run = run()
    k = compiled_run.step(start, 0)
    assert k is not None
    assert (compiled_run.reference is not None) == (min_time > 0)
    states, actions = compiled_run.fly(start, k, flown_on, 2000)
    # To its end, the compiled loop stops a step before (a plan checks arrival there).
    assert len(states) == len(expected) - to_end
    assert to_end or cable != 0.62
    assert not to_end or cable != 0.3  # the short cable's quicker pendulum knocks both off
    np.testing.assert_allclose(states, expected[:len(states)], rtol=0, atol=1e-10)
    assert actions.shape == (len(states), 3)
    assert np.max(np.abs(actions)) <= 3.0
    # Asked for fewer steps, it flies just those.
    short = run()
    assert len(short.fly(start, short.step(start, 0), flown_on, 7)[0]) == min(7, len(states))


def test_a_knocked_reference_hands_back_at_the_same_step():
    """From a start the reference was not planned for (a push after planning), the knock
    check ends the compiled flight where the Python steps end it, and the next step hands
    back to the greedy law."""
    planning = PaperModel()
    settle = TerminalSettle(1.2, min_time_s=12.0)
    start = make_state((-4.0, -3.0, 1.0))
    run = SettleRun(settle, settle.response(planning), 8.0, planning)
    k = run.step(start, 0)
    assert run.reference is not None
    pushed = start.copy()
    pushed[8:10] = (0.9, -0.7)  # rad/s: about 14 deg more swing, after the plan
    python_run = SettleRun(settle, settle.response(planning), 8.0, planning,
                           reference=run.reference)
    expected, to_end = python_flight(python_run, SteppedPaper(), pushed, 2000)
    assert not to_end and len(expected) >= 1  # knocked on the way
    states, _ = run.fly(pushed, k, planning, 2000)
    assert len(states) == len(expected)
    np.testing.assert_allclose(states, expected, rtol=0, atol=1e-10)
    assert run.step(states[-1], len(states)) is None


@pytest.mark.parametrize('budget, min_time', [(10.0, 12.0), (6.0, 12.0), (15.0, 0.0),
                                              (0.0, 0.0)])
@pytest.mark.parametrize('start', [(-2.0, -2.0, 1.0), (7.0, 3.0, -2.0), (0.4, -0.3, 0.1)])
def test_a_plan_on_its_own_model_flies_as_the_python_steps_do(budget, min_time, start):
    """A rollout on the planning model itself flies its settles compiled; one on the same
    model stepped in Python (another class, so not 'the same model') flies the same."""
    planner = GreedyPlanner(COUPLED, model=PaperModel(), max_swing_deg=budget, settle_s=1.2,
                            min_time_s=min_time, goal_horizon_m=0.0 if budget else 6.0)
    state = np.zeros((1, 10))
    state[0, :3] = start
    state[0, 8] = 0.1
    compiled = rollout(planner, PaperModel(), state)
    stepped = rollout(planner, SteppedPaper(), state)
    assert compiled.steps[0] == stepped.steps[0]
    assert compiled.reached[0] and stepped.reached[0]
    np.testing.assert_allclose(compiled.states, stepped.states, rtol=0, atol=1e-9)
    np.testing.assert_allclose(compiled.actions, stepped.actions, rtol=0, atol=1e-9)
