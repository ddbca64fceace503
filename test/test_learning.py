"""Approximate value iteration: fit, smoke runs with tiny budgets, and the shipped psi files."""

from pathlib import Path

import numpy as np
import pytest

from swingfree_core.planning.learning import (
    TrainingConfig,
    fit_psi,
    run_trial,
    train,
    with_overrides,
)
from swingfree_core.planning.psi_file import load_psi
from swingfree_core.planning.value import features

PARAMS = Path(__file__).resolve().parents[1] / 'params'


def test_fit_recovers_a_known_psi():
    rng = np.random.default_rng(0)
    states = rng.uniform(-1, 1, (500, 10)) * [1, 1, 1, 3, 3, 3, 0.17, 0.17, 10, 10]
    true = np.array([-1e5, -1.3e3, -3.2e5, -1.1e3])
    F = features(states)
    for fit in ('nonpositive', 'unconstrained'):
        np.testing.assert_allclose(fit_psi(F, F @ true, fit), true, rtol=1e-6)


def test_nonpositive_fit_never_returns_a_positive_component():
    rng = np.random.default_rng(1)
    F = features(rng.uniform(-1, 1, (300, 10)))
    y = F @ np.array([-1.0, 2.0, -3.0, 4.0])  # the best unconstrained fit has positive parts
    assert np.all(fit_psi(F, y, 'nonpositive') <= 0)
    assert np.any(fit_psi(F, y, 'unconstrained') > 0)


@pytest.mark.parametrize('name', ['train_3d', 'train_2d'])
def test_shipped_configs_are_table_one(name):
    config = TrainingConfig.from_yaml(PARAMS / f'{name}.yaml')
    assert config.gamma == 0.9
    assert config.reward.weights == (10000.0, 750.0, 1.0)
    if name == 'train_3d':
        assert config.actions.size == 13**3 and config.iterations == 1000
        assert config.trials == 100 and config.samples_at(999) > config.samples_at(0)
    else:
        assert config.actions.size == 121**2 and config.iterations == 300
        assert config.trials == 40 and config.samples_at(0) == config.samples_at(299) == 200
    assert np.degrees(config.box_max[6]) == pytest.approx(10.0)
    assert config.box_max[8] == 10.0  # rad/s
    assert config.reward.ground_z == 0.11 and config.reward.ground_penalty == 10000.0


@pytest.mark.parametrize('key,message', [('goal_altitude', 'replaced in version 0.2.0'),
                                         ('groundz', "unknown reward key.*'groundz'")])
def test_a_config_with_an_old_or_misspelt_reward_key_says_which(tmp_path, key, message):
    text = (PARAMS / 'train_3d.yaml').read_text().replace('ground_z:', f'{key}:')
    path = tmp_path / 'old.yaml'
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        TrainingConfig.from_yaml(path)


def test_a_short_trial_is_deterministic_and_ends_negative():
    config = with_overrides(TrainingConfig(), iterations=60, samples_initial=300,
                            samples_growth=0.0)
    a, b = run_trial(config, seed=4), run_trial(config, seed=4)
    np.testing.assert_array_equal(a.psi, b.psi)
    assert a.history.shape == (61, 4)
    assert np.all(a.psi < 0)
    assert not np.array_equal(a.psi, run_trial(config, seed=5).psi)


def test_parallel_training_matches_serial():
    config = with_overrides(TrainingConfig(), iterations=20, samples_initial=200,
                            samples_growth=0.0)
    serial = train(config, seed=10, trials=3, workers=1)
    parallel = train(config, seed=10, trials=3, workers=2)
    for s, p in zip(serial, parallel):
        np.testing.assert_array_equal(s.psi, p.psi)
    assert [r.seed for r in parallel] == [10, 11, 12]


@pytest.mark.parametrize('name,trials', [('psi_3d', 100), ('psi_2d', 40)])
def test_shipped_psi_files_have_every_trial_negative(name, trials):
    data = load_psi(PARAMS / f'{name}.yaml')  # load_psi itself refuses any psi_i >= 0
    assert data['trials'].shape == (trials, 4)
    assert np.all(data['trials'] < 0)
    np.testing.assert_allclose(data['mean'], data['trials'].mean(axis=0))
    for key in ('command', 'seed', 'version', 'config'):
        assert key in data['meta']
