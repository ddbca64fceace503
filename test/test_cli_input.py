"""Bad command-line and file input: one line naming the argument or file, exit status 2.
Beyond the listed cases, hypothesis throws arbitrary numbers and YAML at the same paths."""

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swingfree_core.cli import main
from swingfree_core.errors import ConfigError
from swingfree_core.planning.psi_file import load_psi
from swingfree_core.yaml_io import load_yaml

PSI = 'params/psi_3d.yaml'


def run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    return code, err[-1] if err else ''


@pytest.mark.parametrize('argv, expected', [
    (['--start', 'inf', '0', '0'], 'argument --start: inf is out of range'),
    (['--start', '1e308', '0', '0'], 'argument --start: 1e308 is out of range'),
    (['--start', 'nan', '0', '0'], 'argument --start: nan is out of range'),
    (['--start', '0', '0', '0', '--goal', '0', '-inf', '0'], 'argument --goal'),
    (['--start', '0', '0', '0', '--max-duration', 'inf'], 'argument --max-duration: inf'),
    (['--start', '0', '0', '0', '--max-duration', '-3'], 'argument --max-duration: -3'),
    (['--start', '0', '0', '0', '--action-step', '1e9'], 'argument --action-step: 1e9'),
    (['--start', '0', '0', '0', '--action-step', '0.07'], 'action step 0.07 does not divide'),
    (['--start', '0', '0', '0', '--swing', '90', '0'], 'argument --swing: 90 is out of range'),
    (['--start', '0', '0', '0', '--cable-length', '0'], 'argument --cable-length'),
    (['--start', '0', '0', '0', '--planning-model', 'rk4'],
     "argument --planning-model: invalid choice: 'rk4'"),
])
def test_plan_arguments_out_of_range_give_one_line(capsys, argv, expected):
    code, line = run(['plan', '--psi', PSI] + argv, capsys)
    assert code == 2 and expected in line, line


@pytest.mark.parametrize('budgets, expected', [
    (['-1'], 'argument --budgets: -1 is out of range'),
    (['8', '90'], 'argument --budgets: 90 is out of range'),
    (['nan'], 'argument --budgets: nan is out of range'),
    (['eight'], "argument --budgets: expected a number, got 'eight'"),
])
def test_front_budgets_out_of_range_give_one_line(tmp_path, capsys, budgets, expected):
    code, line = run(['evaluate', '--experiment', 'front', '--out', str(tmp_path),
                      '--budgets', *budgets], capsys)
    assert code == 2 and expected in line, line
    assert not any(tmp_path.iterdir())  # refused before anything ran


def test_yaml_aliases_are_refused_before_they_expand(tmp_path, capsys):
    bomb = tmp_path / 'bomb.yaml'
    lines = ['a0: &a0 [-1.0, -1.0]'] + [f'a{k}: &a{k} [*a{k - 1}, *a{k - 1}, *a{k - 1}]'
                                        for k in range(1, 30)] + ['psi: *a29']
    bomb.write_text('\n'.join(lines) + '\n')
    code, line = run(['plan', '--psi', str(bomb), '--start', '0', '0', '1'], capsys)
    assert code == 2 and line.endswith('YAML aliases are not allowed (line 2)')
    assert len(line) < 200


@pytest.mark.parametrize('change, expected', [
    (('gamma: 0.9', 'gamma: 2'), 'gamma = 2.0 must be between 0 and 1'),
    (('iterations: 1000', 'iterations: 0'), 'iterations = 0 must be at least 1'),
    (('gamma: 0.9', 'gamma: [1, 2]'), 'bad training config'),
])
def test_bad_training_configs_give_one_line_before_training(tmp_path, capsys, change,
                                                            expected):
    text = open('params/train_3d.yaml').read()
    assert change[0] in text
    config = tmp_path / 'c.yaml'
    config.write_text(text.replace(*change))
    code, line = run(['train', '--config', str(config), '--out', str(tmp_path / 'o.yaml')],
                     capsys)
    assert code == 2 and expected in line, line


def test_an_unwritable_out_and_zero_trials_are_refused_before_training(tmp_path, capsys):
    (tmp_path / 'file').write_text('')
    code, line = run(['train', '--config', 'params/train_3d.yaml', '--out',
                      str(tmp_path / 'file' / 'psi.yaml')], capsys)
    assert code == 2 and 'cannot write there' in line
    code, line = run(['train', '--config', 'params/train_3d.yaml', '--out',
                      str(tmp_path / 'psi.yaml'), '--trials', '0'], capsys)
    assert code == 2 and 'argument --trials: 0 is out of range' in line
    assert not (tmp_path / 'psi.yaml').exists()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                          st.text(max_size=6)), min_size=3, max_size=3))
def test_any_start_either_plans_or_gives_one_line(start):
    argv = ['plan', '--psi', PSI, '--max-duration', '0.1', '--start', *map(str, start)]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code in (0, 1, 2)
    def number(v):
        try:
            return float(v)
        except (TypeError, ValueError):
            return math.nan

    finite = all(math.isfinite(number(v)) and abs(number(v)) <= 1e4 for v in start)
    if not finite:
        assert code == 2


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
                    lambda kids: st.lists(kids, max_size=5)
                    | st.dictionaries(st.text(max_size=5), kids, max_size=5), max_leaves=20))
def test_any_yaml_document_is_a_psi_or_one_psi_file_error(tmp_path_factory, doc):
    import yaml
    path = tmp_path_factory.mktemp('psi') / 'psi.yaml'
    path.write_text(yaml.safe_dump({'psi': doc}))
    try:
        data = load_psi(path)
    except ConfigError as exc:
        assert '\n' not in str(exc) and len(str(exc)) < 400
    else:
        assert data['mean'].shape == (4,)


def test_load_yaml_names_the_file(tmp_path):
    with pytest.raises(ConfigError, match='cannot read the mission file'):
        load_yaml(tmp_path / 'missing.yaml', 'mission file')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('a: [1, 2\n')
    with pytest.raises(ConfigError, match=r'bad.yaml: not valid YAML at line 2'):
        load_yaml(bad)
