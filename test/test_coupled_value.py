"""The coupled value function: its quadratic form, its checks, its file, its exact argmax and
its learning (which must reach the discounted Riccati solution of the linearized problem)."""

import numpy as np
import pytest
import yaml
from scipy.linalg import solve_discrete_are

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.planning.actions import ActionGrid
from swingfree_core.planning.argmax import brute_force_argmax, exact_grid_argmax
from swingfree_core.planning.coupled_value import (
    N_COUPLED,
    CoupledValue,
    QuadraticReward,
    coupled_features,
    coupled_weight_matrix,
    fit_negative_definite,
)
from swingfree_core.planning.greedy import FINE_GRID, GreedyPlanner
from swingfree_core.planning.learning import TrainingConfig, run_trial, with_overrides
from swingfree_core.planning.psi_file import load_psi, load_psi_file
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.value import PsiFileError
from swingfree_core.resources import params_dir

MODEL = PaperModel()
SHIPPED = params_dir() / 'psi_coupled.yaml'
SCALE = np.array([1, 1, 1, 3, 3, 3, 0.17, 0.17, 2, 2])


def shipped_value() -> CoupledValue:
    return load_psi_file(SHIPPED)


def test_features_are_the_quadratic_form_of_the_weight_matrix():
    rng = np.random.default_rng(0)
    psi = rng.normal(size=N_COUPLED)
    states = rng.normal(size=(50, 10))
    W = coupled_weight_matrix(psi)
    assert np.allclose(W, W.T)
    assert np.allclose(np.einsum('ni,ij,nj->n', states, W, states),
                       coupled_features(states) @ psi)
    # The x axis (x, v_x, theta, theta_dot) and the y axis (y, v_y, phi, phi_dot) share it.
    swapped = states[:, [1, 0, 2, 4, 3, 5, 7, 6, 9, 8]]
    assert np.allclose(coupled_features(swapped), coupled_features(states))


@pytest.mark.parametrize('psi, message', [
    ([-1.0] * 12, '13 components'),
    ([-1, -1, -1, -1, 0, 0, 0, 0, 0, 0, -1, -1, float('nan')], 'not a finite number'),
    ([-1, -1, -1, -1, 5, 0, 0, 0, 0, 0, -1, -1, 0], 'horizontal quadratic form is not '
                                                     'negative definite'),
    ([-1, -1, -1, -1, 0, 0, 0, 0, 0, 0, -1, 1, 0], 'vertical quadratic form'),
], ids=['short', 'nan', 'indefinite horizontal', 'positive vertical'])
def test_a_coupled_psi_without_a_maximum_at_the_goal_is_refused(psi, message):
    with pytest.raises(PsiFileError, match=message):
        CoupledValue(psi)


def test_shipped_coupled_file_loads_with_every_trial_negative_definite():
    data = load_psi(SHIPPED)
    assert data['features'] == 'coupled'
    assert data['trials'].shape[1] == N_COUPLED and len(data['trials']) >= 10
    for row in data['trials']:
        assert CoupledValue(row).negative_definite
    assert data['meta']['trials_negative_definite'] == len(data['trials'])
    value = load_psi_file(SHIPPED, 3)
    assert isinstance(value, CoupledValue) and np.allclose(value.psi, data['trials'][3])


def test_a_malformed_coupled_file_names_itself(tmp_path):
    doc = yaml.safe_load(SHIPPED.read_text())
    doc['psi']['trials'][1][4] = 1e6           # an indefinite cross term
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(PsiFileError, match=r'bad.yaml: psi.trials\[1\]: the horizontal'):
        load_psi(bad)
    doc['features'] = 'cubic'
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(PsiFileError, match='features must be one of'):
        load_psi(bad)


@pytest.mark.parametrize('grid', [ActionGrid(step=0.5), ActionGrid(step=0.25)],
                         ids=['13^3', '25^3'])
@pytest.mark.parametrize('factor', [0.05, 1.0, 5.0], ids=['near', 'box', 'far'])
def test_exact_argmax_of_the_coupled_value_is_the_brute_force_one(grid, factor):
    value = shipped_value()
    states = np.random.default_rng(int(10 * factor)).uniform(-1, 1, (400, 10)) * SCALE * factor
    fast = exact_grid_argmax(value, grid, MODEL, states)
    brute = brute_force_argmax(value, grid, MODEL, states)
    v_fast = value(MODEL.step(states, grid.values(fast)))
    v_brute = value(MODEL.step(states, grid.values(brute)))
    assert np.all(np.abs(v_fast - v_brute) <= 1e-10 * np.maximum(np.abs(v_brute), 1.0))
    planner = GreedyPlanner(value, grid)
    scalar = np.array([planner.action_index_one(s) for s in states[:100]])
    assert np.array_equal(scalar, fast[:100])


def test_exact_argmax_of_the_coupled_value_on_the_fine_grid():
    value = shipped_value()
    states = np.random.default_rng(5).uniform(-1, 1, (6, 10)) * SCALE
    planner = GreedyPlanner(value, FINE_GRID)
    fast = np.array([planner.action_index_one(s) for s in states])
    assert np.array_equal(fast, brute_force_argmax(value, FINE_GRID, MODEL, states))


def test_negative_definite_fit_recovers_a_known_form_and_never_leaves_the_cone():
    rng = np.random.default_rng(1)
    states = rng.normal(size=(500, 10))
    truth = shipped_value()
    psi = fit_negative_definite(coupled_features(states), truth(states), np.zeros(N_COUPLED))
    assert np.allclose(psi, truth.psi, rtol=1e-5, atol=1e-6 * np.abs(truth.psi).max())
    # Targets of a positive definite form: the best negative semidefinite fit is (near) 0.
    psi = fit_negative_definite(coupled_features(states), -truth(states), truth.psi)
    assert CoupledValue.unchecked(psi).negative_definite or np.abs(psi).max() < 1e-3


def _riccati_psi(config: TrainingConfig) -> np.ndarray:
    """The discounted Riccati solution of the linearized, unconstrained problem, as a psi."""
    tau, length, g = 0.02, config.load.cable_length, config.load.gravity
    h = tau * tau / 2
    A = np.array([[1, tau, 0, 0], [0, 1, 0, 0], [0, 0, 1 - h * g / length, tau],
                  [0, 0, -tau * g / length, 1]])
    B = np.array([[h], [tau], [-h / length], [-tau / length]])
    r = config.reward
    root = np.sqrt(config.gamma)
    P = solve_discrete_are(root * A, root * B, np.diag([r.position, r.velocity, r.swing,
                                                         r.swing_rate]), np.array([[1e-9]]))
    Pz = solve_discrete_are(root * A[:2, :2], root * B[:2], np.diag(
        [r.vertical_position, r.vertical_velocity]), np.array([[1e-9]]))
    from swingfree_core.planning.coupled_value import _HORIZONTAL_PAIRS, _VERTICAL_PAIRS
    return np.array([-P[i, j] * (1 if i == j else 2) for i, j in _HORIZONTAL_PAIRS]
                    + [-Pz[i, j] * (1 if i == j else 2) for i, j in _VERTICAL_PAIRS])


def test_value_iteration_reaches_the_riccati_solution():
    config = with_overrides(TrainingConfig.from_yaml(params_dir() / 'train_coupled.yaml'),
                            gamma=0.95, iterations=250, samples_initial=400)
    result = run_trial(config, seed=3)
    expected = _riccati_psi(config)
    diagonal = [0, 1, 2, 3, 10, 11]
    assert np.allclose(result.psi[diagonal], expected[diagonal], rtol=0.05)
    assert np.allclose(result.psi, expected, rtol=0.1, atol=0.05 * np.abs(expected).max())
    assert CoupledValue(result.psi).negative_definite


def test_a_coupled_config_refuses_a_paper_fit_or_reward(tmp_path):
    doc = yaml.safe_load((params_dir() / 'train_coupled.yaml').read_text())
    doc['fit'] = 'nonpositive'
    path = tmp_path / 'c.yaml'
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(Exception, match="does not suit features 'coupled'"):
        TrainingConfig.from_yaml(path)
    doc['fit'] = 'negative_definite'
    doc['reward']['weights'] = [1, 2, 3]
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(Exception, match=r"unknown reward key\(s\) \['weights'\]"):
        TrainingConfig.from_yaml(path)
    with pytest.raises(Exception, match='must be a number >= 0'):
        QuadraticReward(swing=-1.0)


@pytest.mark.parametrize('simulator', [PaperModel(), PendulumModel()], ids=['paper', 'pendulum'])
def test_the_coupled_planner_arrives_from_other_starts(simulator):
    planner = GreedyPlanner(shipped_value(), max_swing_deg=10.0)
    starts = np.zeros((3, 10))
    starts[:, :3] = [[1.5, -0.5, 0.8], [-0.3, 1.8, -1.2], [0.0, 0.0, 2.0]]
    starts[1, 6:8] = np.radians([4.0, -3.0])
    for start in starts:
        result = rollout(planner, simulator, start[None])
        assert result.reached[0], f'no arrival from {start[:3]}'
        assert result.max_swing_deg()[0] <= 10.5
