"""The time-against-swing front: every method on one case, and the report's files."""

import json

import numpy as np

from swingfree_core.cli import main
from swingfree_core.dynamics.models import PaperModel
from swingfree_core.dynamics.state import make_state, swing_deg
from swingfree_core.evaluation.baselines import dp_lqr, execute
from swingfree_core.evaluation.front import (
    COUPLED_METHODS,
    FrontCase,
    front_case,
    front_verdict,
)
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
    for budget in (10.0, 6.0):  # the minimum-time rows: sooner, within the budget, all won
        fast = by[('coupled, minimum time', budget)]
        assert fast['arrival_time_s'] < by[('coupled', budget)]['arrival_time_s']
        assert fast['worst_max_swing_deg'] <= budget
    verdict = front_verdict(rows)
    assert len(verdict) == 6  # three budgets, with and without the minimum-time approach
    assert all(v['no_more_swing'] for v in verdict if v['method'] == 'coupled, minimum time')
    for v in verdict:
        if v['DP'] is not None:
            assert v['no_more_swing'] == (v['max_swing_deg'] <= min(
                x for x in (v['DP'], v['ZVD']) if x is not None) + 1e-9)


def test_front_report_writes_table_figure_and_json(tmp_path, capsys):
    # Two of the budgets (the default's seven cost most of the run's time).
    assert main(['evaluate', '--experiment', 'front', '--start-sets', '[-1,1]^3',
                 '--simulators', 'pendulum', '--trials', '2', '--budgets', '0', '8', '8',
                 '--out', str(tmp_path), '--json']) == 0
    rows = json.loads(capsys.readouterr().out)  # how many the report has
    doc = json.loads((tmp_path / 'front.json').read_text())
    assert rows == len(doc['rows']) > 20
    for method in COUPLED_METHODS:  # each planner at each budget once
        assert sorted(r['setting'] for r in doc['rows'] if r['method'] == method) == [0.0, 8.0]
    assert all(r['trials'] == 2 for r in doc['rows'])
    text = (tmp_path / 'front.md').read_text()
    assert '## pendulum' in text and 'front_pendulum.png' in text
    assert (tmp_path / 'front_pendulum.png').stat().st_size > 10_000
    assert np.isfinite([r['max_swing_deg'] for r in doc['rows'] if r['reached_pct']]).all()


def test_the_verdict_flies_dp_and_zvd_for_the_planners_own_arrival_time():
    """Each coupled point is judged against DP and ZVD flown for its own arrival time, not
    interpolated between their durations: the paired DP row is DP's own flight for that
    duration from the same start."""
    case = FrontCase('(-2,-2,1)', 'paper', 1, tuple(PAPER), tuple(COUPLED),
                     budgets=(12.0, 8.0))
    rows = front_case(case)
    verdict = front_verdict(rows)
    for v in verdict:
        t = round(v['arrival_time_s'], 2)
        paired = [r for r in rows if r.get('paired') and r['method'] == 'DP'
                  and r['setting'] == t]
        assert len(paired) == 1
        states, _ = execute(dp_lqr(t), PaperModel(), make_state((-2, -2, 1)))
        assert paired[0]['max_swing_deg'] == float(np.max(swing_deg(states)))
        assert v['DP'] == paired[0]['max_swing_deg']
    assert {r['setting'] for r in rows if r.get('paired')} == {
        round(v['arrival_time_s'], 2) for v in verdict}


def test_a_paired_baseline_that_does_not_arrive_is_no_comparison():
    def row(method, setting, arrival, swing, reached=100.0, **extra):
        return dict({'start_set': 's', 'simulator': 'paper', 'method': method,
                     'setting': setting, 'arrival_time_s': arrival, 'max_swing_deg': swing,
                     'reached_pct': reached}, **extra)

    rows = [row('coupled', 10.0, 3.5, 9.0), row('DP', 3.0, 3.0, 12.0),
            row('DP', 4.0, 4.0, 8.0), row('ZVD', 3.0, 3.0, 20.0), row('ZVD', 4.0, 4.0, 15.0)]
    interpolated = front_verdict(rows)[0]
    assert interpolated['DP'] == 10.0 and interpolated['no_more_swing'] is True
    rows += [row('DP', 3.5, 3.5, 8.5, paired=True),
             row('ZVD', 3.5, 3.5, None, reached=0.0, paired=True)]
    paired = front_verdict(rows)[0]
    assert paired['DP'] == 8.5 and paired['ZVD'] is None
    assert paired['no_more_swing'] is False, 'DP flown for 3.5 s swings less than 9 deg'
