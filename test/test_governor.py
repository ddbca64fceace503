"""The budget's reference governor: the aim is the furthest point toward the goal the closed
loop could stop at within the budget, exactly, as the linearized planning model predicts."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.dynamics.state import LoadParams, make_state
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.governor import (
    FALLBACK_POINTS,
    GOVERNED_FRACTION,
    GOVERNOR_HORIZON_S,
    ReferenceGovernor,
)
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.settle import linearize
from swingfree_core.resources import params_dir

COUPLED = load_psi_file(params_dir() / 'psi_coupled.yaml')
PAPER = load_psi_file(params_dir() / 'psi_3d.yaml')


def linear_loop(value, model):
    """``A``, ``B`` of the planning model linearized at hover and the value's feedback ``K``
    (the continuous maximizer of ``V(A x + B a)``)."""
    A, B = linearize(model)
    W = np.zeros((10, 10))
    for i, j, w in value.weight_terms:
        W[i, j] += w
    return A, B, np.linalg.solve(B.T @ W @ B, B.T @ W @ A)


def predicted_peaks(loop, model, state, kappas, horizon_s=GOVERNOR_HORIZON_S):
    """Peak swing amplitude [rad] and action [m/s^2] of the linearized closed loop ``loop``
    (:func:`linear_loop`) aimed at ``(1 - kappa) p``, simulated step by step (the governor's
    prediction, written out), for each of ``kappas``: two arrays."""
    A, B, K = loop
    kappas = np.atleast_1d(np.asarray(kappas, float))
    aims = np.zeros((len(kappas), 10))
    aims[:, :3] = (1.0 - kappas)[:, None] * np.asarray(state[:3])
    omega2 = model.load.gravity / model.load.cable_length
    x = np.tile(np.asarray(state, float), (len(kappas), 1))
    swing, action = np.zeros(len(kappas)), np.zeros(len(kappas))
    for _ in range(int(round(horizon_s / model.tau))):
        a = -(x - aims) @ K.T
        action = np.maximum(action, np.abs(a).max(axis=1))
        x = x @ A.T + a @ B.T
        swing = np.maximum(swing, np.sqrt(x[:, 6] ** 2 + x[:, 7] ** 2
                                          + (x[:, 8] ** 2 + x[:, 9] ** 2) / omega2))
    return swing, action


def plan_states(value, budget, start, swing):
    """Every other state of a governed plan on the paper model."""
    planner = GreedyPlanner(value, max_swing_deg=budget)
    states, _ = rollout(planner, PaperModel(), make_state(start, swing=swing)[None]).trajectory(0)
    return states[::2]


@pytest.mark.parametrize('value', [COUPLED, PAPER], ids=['coupled', 'paper'])
@pytest.mark.parametrize('budget, start, swing', [(5.0, (-3.0, 2.0, 1.0), (0.15, -0.1)),
                                                  (15.0, (-20, -20, 15), (0.0, 0.0))])
def test_the_aim_is_the_furthest_within_the_budget_and_the_limits(value, budget, start, swing):
    """Where some aim keeps the predicted swing within the governed share of the budget and
    the predicted actions within their limits, the aim is the furthest such (a little
    further breaks one of them). Where the limits leave none of the budget's aims, it is the
    end of those nearest to the limits (a little further, or a little closer, breaks the
    budget). Where no aim keeps the budget, it is the one of least predicted swing among the
    fallback's evenly spaced points. Checked against the closed loop simulated step by step,
    along whole plans (one from a knocked start), which meet all three cases."""
    model = PaperModel()
    governor = ReferenceGovernor(value.weight_terms, model, budget)
    loop = linear_loop(value, model)
    level = GOVERNED_FRACTION * math.radians(budget)
    seen = {'furthest': 0, 'nearest end': 0, 'fallback': 0}
    for state in plan_states(value, budget, start, swing):
        kappa = governor.fraction_one(state)
        peaks, actions = predicted_peaks(loop, model, state, [kappa, kappa + 1e-4,
                                                               kappa - 1e-4])
        if peaks[0] <= level * (1 + 1e-6):
            if actions[0] <= 3.0 + 1e-6:
                assert kappa == 1.0 or peaks[1] > level or actions[1] > 3.0
                seen['furthest'] += 1
            else:
                assert kappa in (0.0, 1.0) or peaks[1] > level or peaks[2] > level
                seen['nearest end'] += 1
        else:
            kappas = np.linspace(0.0, 1.0, FALLBACK_POINTS)
            assert kappa == kappas[int(np.argmin(predicted_peaks(loop, model, state,
                                                                 kappas)[0]))]
            seen['fallback'] += 1
    assert min(seen.values()) >= 1 and seen['furthest'] >= 3, seen


def test_other_limits_hold_the_aim_closer_and_the_goal_itself_is_aimed_at():
    governor = ReferenceGovernor(COUPLED.weight_terms, PaperModel(), 10.0)
    state = make_state((-0.1, 0.05, 0.02))
    assert governor.fraction_one(state) == 1.0, 'a short step: straight at the goal'
    assert governor.fraction_one(state, most=0.3) == 0.3
    assert governor.fraction_one(make_state((0.0, 0.0, 0.0))) == 1.0
    far = make_state((-20.0, -20.0, 15.0))
    assert 0.0 < governor.fraction_one(far) < 0.3


def test_the_prediction_follows_the_load():
    """A longer cable swings slower: the same aim is predicted differently."""
    state = make_state((-6.0, 0.0, 0.0), velocity=(2.0, 0.0, 0.0))
    short = ReferenceGovernor(COUPLED.weight_terms, PaperModel(), 8.0)
    long = ReferenceGovernor(COUPLED.weight_terms, PaperModel(LoadParams(cable_length=1.5)),
                             8.0)
    assert short.fraction_one(state) != long.fraction_one(state)


@pytest.mark.parametrize('start, budget', [((-2, -2, 1), 8.0), ((-20, -20, 15), 15.0),
                                           ((6, -4, -5), 5.0), ((0.5, 2.5, -1.0), 10.0),
                                           ((0.0, 0.0, 3.0), 8.0)])  # the aim moves no swing
def test_governed_plans_arrive_and_rarely_lean_on_the_budget(start, budget):
    """On its own model a governed plan arrives and never needs the budget's fallback; on the
    pendulum model it stays within 2 deg of the budget (16.63 deg under 15 from
    (-20,-20,15))."""
    for model in (PaperModel(), PendulumModel()):
        planner = GreedyPlanner(COUPLED, max_swing_deg=budget, settle_s=1.2)
        result = rollout(planner, model, make_state(start)[None])
        assert result.reached[0]
        states, _ = result.trajectory(0)
        amp = np.degrees(ArrivalRule().swing_amplitude(states)).max()
        if isinstance(model, PaperModel):
            assert planner.budget_exceeded_steps == 0 and amp <= budget + 1e-6
        else:
            assert amp <= budget + 2.0
