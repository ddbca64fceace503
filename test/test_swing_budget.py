"""The swing budget: exact on the grid against the brute force, honoured along whole plans,
and what happens when no action can honour it."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel, PendulumModel
from swingfree_core.errors import ConfigError
from swingfree_core.planning.actions import ActionGrid
from swingfree_core.planning.aim import GoalAim
from swingfree_core.planning.argmax_scalar import quadratic_from_affine, terms_array
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import FINE_GRID, GreedyPlanner
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.swing_budget import (
    brute_force_budget_argmax,
    budget_quadratic,
    constrained_argmax_one,
)
from swingfree_core.planning.value import PsiBatch, ValueFunction
from swingfree_core.resources import params_dir

MODEL = PaperModel()
PAPER = load_psi_file(params_dir() / 'psi_3d.yaml')
COUPLED = load_psi_file(params_dir() / 'psi_coupled.yaml')
OMEGA = math.sqrt(9.81 / 0.62)


def states_near_the_budget(n, budget_deg, seed, spread=(0.5, 1.3)):
    """Random positions and speeds, with a predicted swing around the budget."""
    rng = np.random.default_rng(seed)
    s = rng.uniform(-1, 1, (n, 10)) * np.array([3, 3, 3, 2, 2, 2, 0, 0, 0, 0])
    amp = np.radians(budget_deg) * rng.uniform(*spread, n)
    d = rng.normal(size=(n, 4))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    s[:, 6:8] = amp[:, None] * d[:, :2]
    s[:, 8:10] = amp[:, None] * d[:, 2:] * OMEGA
    return s


def amplitude_deg(states):
    return np.degrees(ArrivalRule().swing_amplitude(states))


@pytest.mark.parametrize('value', [PAPER, COUPLED], ids=['paper', 'coupled'])
@pytest.mark.parametrize('grid', [ActionGrid(step=0.5), ActionGrid(step=0.25)],
                         ids=['13^3', '25^3'])
@pytest.mark.parametrize('budget', [2.0, 8.0, 15.0])
def test_budgeted_choice_is_the_brute_force_one(value, grid, budget):
    planner = GreedyPlanner(value, grid, max_swing_deg=budget)
    beyond = infeasible = 0
    for state in states_near_the_budget(60, budget, seed=int(budget * 10) + grid.size):
        ours = planner.action_index_one(state)
        aimed = planner.aimed_states(state[None])[0]  # the budget's braking horizon
        reference, _ = brute_force_budget_argmax(value, grid, MODEL, aimed,
                                                 math.radians(budget))
        assert ours == reference, (state.tolist(), ours, reference)
        beyond += amplitude_deg(state) > budget
        # The solver on its own, held to the budget itself: the fallback branch too.
        c, B = (np.array(m) for m in MODEL.affine_one(state))
        Qu, u = quadratic_from_affine(c, B, terms_array(value.weight_terms), grid.lower,
                                      grid.step)
        K, k, k0 = budget_quadratic(c, B, grid.lower, grid.step, OMEGA ** 2)
        counts = grid.counts
        fixed, feasible, _ = constrained_argmax_one(Qu, u, counts, K, k, k0,
                                                    math.radians(budget) ** 2)
        reference, ref_feasible = brute_force_budget_argmax(
            value, grid, MODEL, state, math.radians(budget), hold_own_swing=False)
        assert (fixed, feasible) == (reference, ref_feasible), state.tolist()
        infeasible += not feasible
    assert 0 < beyond < 60 and 0 < infeasible < 60, 'every branch must be exercised'


def test_budgeted_choice_on_the_fine_grid():
    for value in (PAPER, COUPLED):
        planner = GreedyPlanner(value, FINE_GRID, max_swing_deg=6.0)
        for state in states_near_the_budget(4, 6.0, seed=11, spread=(0.8, 1.05)):
            aimed = planner.aimed_states(state[None])[0]
            ref, _ = brute_force_budget_argmax(value, FINE_GRID, MODEL, aimed, math.radians(6))
            assert planner.action_index_one(state) == ref


@pytest.mark.parametrize('start, budget', [((-20, -20, 15), 15.0), ((6, -4, -5), 8.0),
                                           ((-2, -2, 1), 6.0)])
def test_budgeted_plans_are_exact_where_the_box_binds(start, budget):
    """Along whole plans the warm-started solver meets grid bounds (far goals ask for more
    than 3 m/s^2 on some axis) and a budget that binds step after step: every binding step
    sampled is checked against the brute force on the fine grid."""
    planner, replay = (GreedyPlanner(COUPLED, max_swing_deg=budget, goal_horizon_m=6.0)
                       for _ in range(2))
    for p in (planner, replay):  # the governor keeps plans off the budget: aim without it
        p.aim = GoalAim.of(6.0, budget)
    state = np.zeros(10)
    state[:3] = start
    states, _ = rollout(planner, MODEL, state[None]).trajectory(0)
    free = GreedyPlanner(COUPLED, goal_horizon_m=6.0)
    binding = [n for n, s in enumerate(states[:-1])
               if amplitude_deg(MODEL.step(s, free.grid.values(free.action_index_one(s))))
               > budget]
    checked = set(np.linspace(0, len(binding) - 1, 4).astype(int).tolist())
    at_bound = 0
    for n in range(len(states) - 1):
        ours = replay.action_index_one(states[n])
        if n in binding and binding.index(n) in checked:
            shifted = replay.aimed_states(states[n][None])[0]
            ref, _ = brute_force_budget_argmax(COUPLED, FINE_GRID, MODEL, shifted,
                                               math.radians(budget))
            assert ours == ref, (n, states[n].tolist())
            at_bound += 0 in ours or 120 in ours
    assert len(binding) >= 4 and at_bound >= 1


def test_the_batch_path_gives_the_same_budgeted_actions():
    states = states_near_the_budget(40, 8.0, seed=4)
    for value in (PAPER, COUPLED):
        planner = GreedyPlanner(value, ActionGrid(step=0.25), max_swing_deg=8.0)
        one = np.array([planner.grid.values(planner.action_index_one(s)) for s in states])
        assert np.array_equal(planner.actions(states), one)
    batch = GreedyPlanner(PsiBatch(np.repeat(PAPER.psi[None], 40, axis=0)),
                          ActionGrid(step=0.25), max_swing_deg=8.0)
    single = GreedyPlanner(PAPER, ActionGrid(step=0.25), max_swing_deg=8.0)
    assert np.array_equal(batch.actions(states), single.actions(states))


@pytest.mark.parametrize('start, budget', [((-2, -2, 1), 10.0), ((1.5, 0.3, -0.8), 4.0),
                                           ((-20, -20, 15), 15.0), ((0.2, -1.9, 0.0), 2.5)])
def test_a_plan_never_breaks_the_budget_on_its_own_model(start, budget):
    for value, horizon in ((PAPER, 0.0), (COUPLED, 6.0)):
        planner = GreedyPlanner(value, max_swing_deg=budget, goal_horizon_m=horizon)
        state = np.zeros(10)
        state[:3] = start
        result = rollout(planner, MODEL, state[None])
        states, _ = result.trajectory(0)
        assert result.reached[0]
        assert planner.budget_exceeded_steps == 0
        assert amplitude_deg(states).max() <= budget + 1e-9
        unbudgeted = rollout(GreedyPlanner(value, goal_horizon_m=horizon), MODEL, state[None])
        if unbudgeted.max_swing_deg()[0] > budget + 0.5:
            assert result.max_swing_deg()[0] < unbudgeted.max_swing_deg()[0]


@pytest.mark.parametrize('simulator, growth', [(MODEL, 1e-9), (PendulumModel(), 0.5)],
                         ids=['own model', 'pendulum'])
def test_a_swing_beyond_the_budget_never_grows_and_the_value_brings_it_back(simulator, growth):
    """On the planning model the predicted swing never grows; on another, each step's model
    error may add a little (here at most ``growth`` deg over where it started)."""
    state = np.zeros(10)
    state[:3] = (-1.0, 0.5, 0.3)
    state[6:8] = np.radians([12.0, -9.0])      # 15 deg, the budget is 5
    planner = GreedyPlanner(COUPLED, max_swing_deg=5.0)
    result = rollout(planner, simulator, state[None])
    states, _ = result.trajectory(0)
    amp = amplitude_deg(states)
    back = int(np.argmax(amp <= 5.0 + 1e-6))
    assert 0 < back < 60, 'back within the budget in about a second'
    if simulator is MODEL:
        assert np.all(np.diff(amp[:back + 1]) <= 1e-9)
    assert amp[:back + 1].max() <= amp[0] + growth
    assert planner.budget_exceeded_steps >= back - 1
    assert amp[back:].max() <= 5.0 + growth, 'and it stays within once back'
    assert result.reached[0] and result.steps[0] * 0.02 < 5.0


@pytest.mark.parametrize('value, budget', [(COUPLED, 5.0), (COUPLED, 10.0), (PAPER, 5.0)],
                         ids=['coupled 5', 'coupled 10', 'paper 5'])
def test_knocked_starts_arrive_instead_of_orbiting_the_goal(value, budget):
    """Starts with up to 15 deg of swing, far beyond a small budget: the budget cannot brake
    the speed a far aim asks for, and without the braking horizon some of these plans orbit
    the goal at the budget's swing and leave (``bench/budget_robustness.py``)."""
    rng = np.random.default_rng(7)
    for _ in range(12):
        swing = np.radians(rng.uniform(5, 15)) * rng.normal(size=2) / np.sqrt(2)
        start = np.zeros(10)
        start[:3] = rng.uniform(-3, 3, 3)
        start[6:8] = swing
        planner = GreedyPlanner(value, max_swing_deg=budget, goal_horizon_m=6.0, settle_s=1.2)
        result = rollout(planner, MODEL, start[None])
        states, _ = result.trajectory(0)
        assert result.reached[0], start.tolist()
        assert np.linalg.norm(states[:, :3], axis=1).max() <= np.linalg.norm(start[:3]) + 1.0


@pytest.mark.parametrize('bad', [-1.0, float('nan'), float('inf')])
def test_a_bad_budget_is_refused(bad):
    with pytest.raises(ConfigError, match='max_swing_deg must be a number >= 0'):
        GreedyPlanner(PAPER, max_swing_deg=bad)


@pytest.mark.parametrize('budget', [0.0, 8.0])
@pytest.mark.parametrize('index, bad', [(0, float('nan')), (4, float('inf')), (8, float('nan'))])
def test_a_state_that_is_not_finite_is_refused(budget, index, bad):
    """The compiled solvers would choose some action from NaN or inf; the planner refuses
    the state instead, and plans the next one as before."""
    planner = GreedyPlanner(COUPLED, max_swing_deg=budget)
    state = [-2.0, -2.0, 1.0, 0.5, 0.0, 0.0, 0.1, 0.0, 0.0, 0.2]
    good = planner.action_index_one(state)
    state[index] = bad
    with pytest.raises(ValueError, match='not finite'):
        planner.action_index_one(state)
    state[index] = 0.0 if index != 0 else -2.0
    assert planner.action_index_one(state) == good


def test_no_budget_is_the_plain_greedy_rule():
    states = states_near_the_budget(30, 10.0, seed=9)
    plain = GreedyPlanner(ValueFunction(PAPER.psi), ActionGrid(step=0.25))
    zero = GreedyPlanner(ValueFunction(PAPER.psi), ActionGrid(step=0.25), max_swing_deg=0.0)
    assert np.array_equal(plain.actions(states), zero.actions(states))


WARM_UP_CHECK = """
import json, numba, numpy as np
from swingfree_core.dynamics.models import PaperModel
from swingfree_core.planning import argmax_scalar, budget_multiplier, governor, quadric_ranges
from swingfree_core.planning import swing_budget
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.rollout import rollout
from swingfree_core.planning.psi_file import load_psi_file
from swingfree_core.resources import params_dir

def signatures():
    return {f"{m.__name__}.{n}": len(f.signatures)
            for m in (argmax_scalar, budget_multiplier, governor, quadric_ranges, swing_budget)
            for n, f in vars(m).items()
            if isinstance(f, numba.core.registry.CPUDispatcher) and f.__module__ == m.__name__}

value = load_psi_file(params_dir() / "psi_coupled.yaml")
GreedyPlanner(value, max_swing_deg=8.0, settle_s=1.2).warm_up()
warm = signatures()
for start, budget in (((-20, -20, 15), 4.0), ((-2, -2, 1), 10.0), ((0.5, 0.2, 0.1), 2.0)):
    s = np.zeros((1, 10))
    s[0, :3], s[0, 8] = start, 0.8
    rollout(GreedyPlanner(value, max_swing_deg=budget, settle_s=1.2), PaperModel(), s)
print(json.dumps([warm, signatures()]))
"""


def test_the_warm_up_compiles_every_solver_a_plan_calls():
    """A node warms its planner up before it serves the first plan (``warm_up``): in a fresh
    process, the solvers a plan calls from Python are compiled by it, and budgeted plans
    from far, near and swinging starts compile nothing more."""
    out = subprocess.run([sys.executable, '-c', WARM_UP_CHECK], capture_output=True,
                         text=True, timeout=280, check=True)
    warm, after = json.loads(out.stdout)
    entry = ['argmax_scalar.quadratic_from_affine', 'argmax_scalar.exact_grid_argmax_one',
             'governor._fraction', 'swing_budget.budget_quadratic', 'swing_budget._constrained']
    assert all(warm[f'swingfree_core.planning.{name}'] == 1 for name in entry), warm
    assert after == warm
