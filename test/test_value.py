"""Features, reward, and the psi file checks (each failure is one clear line)."""

import subprocess
import sys

import numpy as np
import pytest

from swingfree_core.dynamics.state import make_state
from swingfree_core.planning.psi_file import load_psi, load_psi_file, save_psi_file
from swingfree_core.planning.value import PsiBatch, PsiFileError, Reward, ValueFunction, features


def test_features_are_the_squared_block_norms():
    s = make_state((1, 2, 2), (0, 3, 4), (0.1, 0.2), (3, 4))
    np.testing.assert_allclose(features(s), [9.0, 25.0, 0.05, 25.0])


def test_reward_terms():
    r = Reward()
    at_goal = np.zeros(10)
    # Equilibrium bonus; the ground penalty's threshold (ground_z = 0.11 m) lies above the goal.
    assert r(at_goal) == pytest.approx(750 * 14 - 10000)
    assert Reward(ground_z=0.0)(at_goal) == pytest.approx(750 * 14)
    s = make_state((0.5, 0, 0.2), swing=(0.1, 0.0), swing_rate=(1.0, 0.0))
    assert r(s) == pytest.approx(-10000 * 0.29 - 750 * 0.01)
    below = make_state((0.5, 0, -0.2), swing=(0.1, 0.0), swing_rate=(1.0, 0.0))
    assert r(below) == pytest.approx(r(s) - 10000)  # the ground penalty
    just_under, just_over = make_state((0, 0, 0.109)), make_state((0, 0, 0.111))
    assert r(just_over) - r(just_under) == pytest.approx(10000, rel=1e-3)


def test_value_function_refuses_a_non_negative_psi():
    with pytest.raises(PsiFileError, match=r'psi\[2\] = 0 >= 0'):
        ValueFunction([-1.0, -1.0, 0.0, -1.0])
    with pytest.raises(PsiFileError, match='4 components'):
        ValueFunction([-1.0, -1.0])
    with pytest.raises(PsiFileError, match='finite'):
        ValueFunction([-1.0, float('nan'), -1.0, -1.0])


def test_psi_batch_values_each_row_with_its_own_psi():
    batch = PsiBatch([[-1, -2, -3, -4], [-5, -6, -7, -8]])
    s = np.random.default_rng(0).uniform(-1, 1, (2, 10))
    expected = [ValueFunction(batch.psi[k])(s[k]) for k in range(2)]
    np.testing.assert_allclose(batch(s), expected)
    np.testing.assert_allclose(batch.take([1]).psi, [[-5, -6, -7, -8]])


def test_psi_file_round_trip(tmp_path):
    path = tmp_path / 'psi.yaml'
    trials = np.array([[-1.0, -2, -3, -4], [-3.0, -2, -1, -4]])
    save_psi_file(path, trials.mean(0), trials, {'command': 'x', 'seed': 3})
    data = load_psi(path)
    np.testing.assert_allclose(data['mean'], trials.mean(0))
    np.testing.assert_allclose(data['trials'], trials)
    assert data['meta']['seed'] == 3
    assert load_psi_file(path, 1).psi.tolist() == [-3.0, -2, -1, -4]
    with pytest.raises(PsiFileError, match='trial 5 does not exist'):
        load_psi_file(path, 5)


BAD_FILES = {
    'missing': (None, 'psi file not found'),
    'bad_yaml': ('psi: [1, 2\n  - ]: x', 'not valid YAML'),
    'no_psi': ('weights: [1, 2]\n', "'psi' key"),
    'wrong_length': ('psi: {mean: [-1, -2, -3]}\n', '4 components, got 3'),
    'nan': ('psi: {mean: [-1, .nan, -3, -4]}\n', r'psi.mean: psi\[1\] is nan'),
    'positive': ('psi: {mean: [-1, -2, 3, -4]}\n', r'psi\[2\] = 3 >= 0'),
    'bad_trial': ('psi: {mean: [-1, -2, -3, -4], trials: [[-1, -2, -3, 0.5]]}\n',
                  r'psi.trials\[0\]: psi\[3\] = 0.5 >= 0'),
    'text': ('psi: {mean: [a, b, c, d]}\n', 'must be 4 numbers'),
}


@pytest.mark.parametrize('case', sorted(BAD_FILES))
def test_bad_psi_files_fail_with_one_line_naming_the_file(tmp_path, case):
    text, message = BAD_FILES[case]
    path = tmp_path / f'{case}.yaml'
    if text is not None:
        path.write_text(text)
    with pytest.raises(PsiFileError, match=message) as info:
        load_psi_file(path)
    assert str(path) in str(info.value)
    assert '\n' not in str(info.value)


def test_cli_reports_a_bad_psi_file_without_a_traceback(tmp_path):
    path = tmp_path / 'psi.yaml'
    path.write_text('psi: {mean: [-1, -2, 3, -4]}\n')
    proc = subprocess.run([sys.executable, '-m', 'swingfree_core', 'plan', '--psi', str(path),
                           '--start', '-2', '-2', '1'], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert str(path) in lines[0] and 'psi[2] = 3 >= 0' in lines[0]
