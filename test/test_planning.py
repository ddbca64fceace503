"""The learned greedy planner on the paper model: the behaviour the method must show.

Every check runs with the mean psi and with every trial's psi of params/psi_3d.yaml, all
trials side by side in one vectorized rollout.
"""

from pathlib import Path

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.dynamics.state import make_state, swing_deg
from swingfree_core.evaluation.trajectory_csv import read_trajectory_csv
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import FINE_GRID, GreedyPlanner
from swingfree_core.planning.psi_file import load_psi
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.value import PsiBatch, ValueFunction

PSI_3D = load_psi(Path(__file__).resolve().parents[1] / 'params' / 'psi_3d.yaml')
ALL_PSI = np.vstack([PSI_3D['mean'][None], PSI_3D['trials']])  # row 0: the mean


def fly(starts, psi=ALL_PSI, simulator=None, max_duration=15.0):
    planner = GreedyPlanner(PsiBatch(psi), FINE_GRID)
    return rollout(planner, simulator or PaperModel(), starts, max_duration)


def test_from_minus_two_arrives_swing_free_with_every_psi():
    starts = np.repeat(make_state((-2.0, -2.0, 1.0))[None], len(ALL_PSI), axis=0)
    result = fly(starts)
    assert result.reached.all()
    assert np.all(result.arrival_time < 10.0)
    assert np.all(swing_deg(result.final_states()) < 1.0)
    swings = result.max_swing_deg()
    worst = int(np.argmax(swings))
    assert np.all(swings < 15.0), f'psi row {worst}: max swing {swings[worst]:.2f} deg'


def test_every_random_start_inside_the_box_arrives():
    positions = np.random.default_rng(2013).uniform(-1, 1, (100, 3))
    starts = np.array([make_state(p) for p in positions])
    # Every psi (rows) from every start (columns), all in one vectorized rollout.
    result = fly(np.tile(starts, (len(ALL_PSI), 1)), np.repeat(ALL_PSI, len(starts), axis=0))
    missed = np.argwhere(~result.reached.reshape(len(ALL_PSI), len(starts)))
    assert missed.size == 0, f'(psi row, start) that did not arrive: {missed.tolist()[:10]}'


def test_from_far_away_arrives_within_fifteen_seconds():
    starts = np.repeat(make_state((-20.0, -20.0, 15.0))[None], len(ALL_PSI), axis=0)
    result = fly(starts)
    assert result.reached.all()
    assert np.all(result.arrival_time <= 15.0)


def test_batched_rollout_equals_the_single_trajectory_path():
    start = make_state((-2.0, -2.0, 1.0), swing=np.radians([5.0, -3.0]))
    single = rollout(GreedyPlanner(ValueFunction(ALL_PSI[3])), PaperModel(), start[None])
    batched = fly(np.repeat(start[None], 2, 0), ALL_PSI[[3, 3]])
    assert single.steps[0] == batched.steps[0]
    np.testing.assert_array_equal(single.actions[:, 0], batched.actions[:, 1])


def test_transfer_to_the_pendulum_model_still_arrives():
    start = make_state((-2.0, -2.0, 1.0))[None]
    result = rollout(GreedyPlanner(ValueFunction(ALL_PSI[0])), PendulumModel(), start)
    assert result.reached[0]


def test_a_start_at_the_goal_takes_no_step():
    result = fly(np.zeros((1, 10)), ALL_PSI[:1])
    assert result.steps[0] == 0 and result.reached[0]


def test_arrival_rule_demands_the_load_at_rest():
    rule = ArrivalRule()
    still = np.zeros(10)
    passing = make_state(swing_rate=(np.radians(10.0), 0.0))  # through vertical at 10 deg/s
    assert rule.arrived(still) and not rule.arrived(passing)
    assert rule.arrived_one(still.tolist()) and not rule.arrived_one(passing.tolist())


@pytest.mark.parametrize('simulator', ['paper', 'noisy', 'pendulum'])
def test_plan_cli_writes_csv_and_json(tmp_path, simulator, python, repo):
    import json
    import subprocess
    out = tmp_path / 'plan.csv'
    proc = subprocess.run(
        [python, '-m', 'swingfree_core', 'plan', '--psi', str(repo / 'params/psi_3d.yaml'),
         '--start', '-2', '-2', '1', '--simulator', simulator, '--out', str(out), '--json'],
        capture_output=True, text=True, timeout=120)
    summary = json.loads(proc.stdout)
    assert proc.returncode == (0 if summary['reached'] else 1)
    assert set(summary) >= {'reached', 'arrival_time_s', 'final_distance_m', 'final_swing_deg',
                            'max_swing_deg', 'steps'}
    rows = out.read_text().splitlines()
    assert rows[0].startswith('t,x,y,z,vx') and len(rows) == summary['steps'] + 2
    columns = read_trajectory_csv(out)
    assert columns['x'][0] == -2.0 and columns['z'][0] == 1.0
    assert columns['t'][-1] == pytest.approx(summary['steps'] * 0.02)
