"""The time-against-swing front: every method on one case, and the report's files."""

import json
from types import SimpleNamespace

import numpy as np

from swingfree_core.evaluation.front import FrontCase, front_case, front_verdict
from swingfree_core.evaluation.reports import run_experiment
from swingfree_core.planning.psi_file import load_psi
from swingfree_core.resources import params_dir

PAPER = load_psi(params_dir() / 'psi_3d.yaml')['mean']
COUPLED = load_psi(params_dir() / 'psi_coupled.yaml')['mean']


def test_front_rows_of_one_case():
    case = FrontCase('(-2,-2,1)', 'paper', 1, tuple(PAPER), tuple(COUPLED),
                     budgets=(0.0, 10.0, 6.0))
    rows = front_case(case)
    by = {(r['method'], r['setting']): r for r in rows}
    paper = by[('paper preset', 0.0)]
    assert paper['reached_pct'] == 100 and 5.0 < paper['arrival_time_s'] < 7.0
    for budget in (10.0, 6.0):
        assert by[('coupled', budget)]['worst_max_swing_deg'] <= budget + 0.02
        assert by[('coupled', budget)]['residual_swing_deg'] <= 0.3, 'the settle'
    assert by[('coupled', 6.0)]['arrival_time_s'] > by[('coupled', 10.0)]['arrival_time_s']
    dp = sorted((r['setting'], r['max_swing_deg']) for r in rows if r['method'] == 'DP')
    assert dp[0][1] > dp[-1][1], 'a longer DP trajectory swings less'
    methods = {r['method'] for r in rows}
    assert {'DP', 'ZV', 'ZVD', 'cubic', 'minimum jerk'} <= methods
    verdict = front_verdict(rows)
    assert len(verdict) == 3
    for v in verdict:
        if v['DP'] is not None:
            assert v['no_more_swing'] == (v['max_swing_deg'] <= min(
                x for x in (v['DP'], v['ZVD']) if x is not None) + 1e-9)


def test_front_report_writes_table_figure_and_json(tmp_path):
    args = SimpleNamespace(psi_3d=params_dir() / 'psi_3d.yaml',
                           psi_coupled=params_dir() / 'psi_coupled.yaml',
                           start_sets=['[-1,1]^3'], simulators=['pendulum'], seed=0, trials=2)
    summary = run_experiment('front', args, tmp_path)
    doc = json.loads((tmp_path / 'front.json').read_text())
    assert summary['rows'] == len(doc['rows']) > 20
    assert all(r['trials'] == 2 for r in doc['rows'])
    text = (tmp_path / 'front.md').read_text()
    assert '## pendulum' in text and 'front_pendulum.png' in text
    assert (tmp_path / 'front_pendulum.png').stat().st_size > 10_000
    assert np.isfinite([r['max_swing_deg'] for r in doc['rows'] if r['reached_pct']]).all()
