"""Each experiment of `swingfree evaluate`, with 3 trials: structure and invariants."""

import json
import subprocess
import sys

import pytest

from swingfree_core.planning.arrival import ArrivalRule

KEYS = ('arrival_time_s', 'final_distance_m', 'final_swing_deg', 'max_swing_deg',
        'residual_swing_deg')


def evaluate(name, tmp_path, *extra):
    proc = subprocess.run([sys.executable, '-m', 'swingfree_core', 'evaluate', '--experiment',
                           name, '--trials', '3', '--out', str(tmp_path), '--json', *extra],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_table2_rows(tmp_path):
    rows = evaluate('table2', tmp_path)
    assert [(r['start_set'], r['simulator']) for r in rows] == [
        (s, m) for s in ('(-2,-2,1)', '(-20,-20,15)', '[4,5]^3', '[-1,1]^3')
        for m in ('paper', 'noisy', 'pendulum')]
    rule = ArrivalRule()
    for r in rows:
        assert r['trials'] == 3 and 0.0 <= r['reached_pct'] <= 100.0
        for key in KEYS:
            assert set(r[key]) == {'mean', 'std'}
        if r['reached_pct'] > 0:
            assert r['final_distance_m']['mean'] <= rule.radius
            assert r['final_swing_deg']['mean'] <= rule.swing_deg
            assert r['arrival_time_s']['mean'] <= 15.0
            assert r['max_swing_deg']['mean'] >= r['final_swing_deg']['mean']
    paper = {r['start_set']: r for r in rows if r['simulator'] == 'paper'}
    assert paper['(-2,-2,1)']['reached_pct'] == 100.0
    assert json.loads((tmp_path / 'table2.json').read_text()) == rows
    assert '| (-2,-2,1) | paper | 100 |' in (tmp_path / 'table2.md').read_text()
    assert evaluate('table2', tmp_path / 'again') == rows  # deterministic given the seed


def test_baselines_tables_and_figures(tmp_path):
    result = evaluate('baselines', tmp_path)
    for sim, table in result['tables'].items():
        names = [m['method'] for m in table]
        assert names == ['AVI (learned)', 'cubic', 'DP', 'ZV', 'ZVD'], sim
        durations = {m['duration_s'] for m in table}
        assert len(durations) == 1  # every baseline lasts as long as the learned trajectory
    for path in result['files']:
        if path.endswith('.png'):
            assert (tmp_path / path.split('/')[-1]).stat().st_size > 20_000


@pytest.mark.parametrize('name', ['trajectories', 'waypoints'])
def test_trajectory_experiments(tmp_path, name):
    result = evaluate(name, tmp_path)
    if name == 'trajectories':
        assert result['trials'] == 3 and len(result['arrival_time_s']) == 3
    else:
        assert [s['segment'] for s in result['segments']] == list(range(1, 10))
        for a, b in zip(result['segments'], result['segments'][1:]):
            assert b['start_swing_deg'] == pytest.approx(a['final_swing_deg'])
        assert all(s['reached'] for s in result['segments'])
    assert (tmp_path / f'{name}.png').stat().st_size > 20_000
