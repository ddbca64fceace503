"""The pendulum planning model: the pendulum's physics in an affine step, and a swing budget
that holds on the pendulum simulator where the paper model's breaks it."""

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.dynamics.planning_models import PendulumStepModel, make_planning_model
from swingfree_core.dynamics.state import LoadParams, make_state
from swingfree_core.errors import ConfigError
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.settle import linearize
from swingfree_core.resources import params_dir

G, L = 9.81, 0.62


def random_states(rng, n):
    return rng.uniform(-1, 1, (n, 10)) * [3, 3, 3, 3, 3, 3, 0.6, 0.6, 5, 5]


def test_its_affine_form_is_its_step():
    model = PendulumStepModel()
    rng = np.random.default_rng(11)
    states, actions = random_states(rng, 60), rng.uniform(-3, 3, (60, 3))
    batch = model.step(states, actions)
    for s, a, out in zip(states, actions, batch):
        c, B = model.affine_one(s)
        np.testing.assert_allclose(c + B @ a, out, atol=1e-12)
    assert model.step(states[:4, None, :], actions[None, :5, :]).shape == (4, 5, 10)


def test_it_is_the_pendulum_model_to_second_order_in_the_step():
    rng = np.random.default_rng(12)
    states, actions = random_states(rng, 200), rng.uniform(-3, 3, (200, 3))
    errors = []
    for tau in (0.02, 0.01):
        held = PendulumStepModel(tau=tau).step(states, actions)
        exact = PendulumModel(tau=tau, substeps=16).step(states, actions)
        np.testing.assert_allclose(held[:, :6], exact[:, :6], atol=1e-12)  # the vehicle
        errors.append(np.max(np.abs(held[:, 8:] - exact[:, 8:])))
    # The rates' one-step error is O(tau^2): halving the step cuts it about 4x.
    assert errors[0] < 0.05 and 3.0 < errors[0] / errors[1] < 5.0, errors


@pytest.mark.parametrize('a_z', [-4.0, -1.5, 2.0, 5.0])
def test_accelerating_down_softens_the_pendulum_as_physics_has_it(a_z):
    """At small angles the restoring term is -(g + a_z) phi / L; the paper's equations have
    -(g - a_z) phi / L, the opposite sign of a_z."""
    phi = 0.05
    state = make_state(swing=(phi, 0.0))[None]
    action = np.array([[0.0, 0.0, a_z]])
    pendulum = PendulumStepModel().swing_acceleration(state, action)[0, 0]
    paper = PaperModel().swing_acceleration(state[:, 6:8], action)[0, 0]
    np.testing.assert_allclose(pendulum, -(G + a_z) * np.sin(phi) / L, rtol=1e-9)
    np.testing.assert_allclose(paper, -(G - a_z) * np.sin(phi) / L, rtol=1e-9)
    np.testing.assert_allclose(pendulum, PendulumModel().swing_acceleration(state, action)[0, 0])


def test_about_hover_it_linearizes_as_the_paper_model():
    """So the governor's and the settle's linear predictions hold for both."""
    for a_p, a_q in zip(linearize(PendulumStepModel()), linearize(PaperModel())):
        np.testing.assert_allclose(a_p, a_q, atol=1e-6)


def test_planning_models_by_name():
    load = LoadParams(cable_length=1.1)
    assert type(make_planning_model('paper', load)) is PaperModel
    model = make_planning_model('pendulum', load, tau=0.01)
    assert isinstance(model, PendulumStepModel) and model.load == load and model.tau == 0.01
    with pytest.raises(ConfigError, match="unknown planning model 'rk4'.*paper, pendulum"):
        make_planning_model('rk4')


COUPLED = load_psi_file(params_dir() / 'psi_coupled.yaml')


def flown_swing(planning_model: str, start, budget: float) -> tuple[bool, float]:
    planner = GreedyPlanner(COUPLED, model=make_planning_model(planning_model),
                            max_swing_deg=budget, settle_s=1.2)
    result = rollout(planner, PendulumModel(), make_state(start)[None])
    return bool(result.reached[0]), float(result.max_swing_deg()[0])


@pytest.mark.parametrize('start, budget', [((-20.0, -20.0, 15.0), 15.0),
                                           ((-20.0, -20.0, 15.0), 10.0),
                                           ((4.5, 4.2, 4.8), 10.0),
                                           ((5.0, -3.0, -6.0), 12.0),
                                           ((-2.0, -2.0, 1.0), 8.0)])
def test_on_the_pendulum_simulator_the_budget_holds_with_the_pendulum_planning_model(
        start, budget):
    reached, swing = flown_swing('pendulum', start, budget)
    assert reached and swing <= budget + 0.02, swing


def test_descending_far_the_paper_planning_model_breaks_the_budget_on_the_pendulum():
    """Why the pendulum planning model exists: the paper model, accelerating down, expects a
    stiffer pendulum than the one it flies."""
    reached, swing = flown_swing('paper', (-20.0, -20.0, 15.0), 15.0)
    assert reached and swing > 16.0, swing


def test_the_plan_command_predicts_with_the_chosen_model(capsys):
    """The CLI's --planning-model reaches the planner: the far descent differs as above."""
    import json

    from swingfree_core.cli import main
    figures = {}
    for name in ('paper', 'pendulum'):
        assert main(['plan', '--psi', str(params_dir() / 'psi_coupled.yaml'), '--start', '-20',
                     '-20', '15', '--max-swing-deg', '15', '--settle', '1.2', '--simulator',
                     'pendulum', '--planning-model', name, '--json']) == 0
        figures[name] = json.loads(capsys.readouterr().out)
    assert figures['pendulum']['max_swing_deg'] <= 15.02 < 16.0 < figures['paper']['max_swing_deg']
    assert figures['pendulum']['arrival_time_s'] > figures['paper']['arrival_time_s']
