"""The exact fast argmax picks the brute-force action (ties aside), in both implementations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swingfree_core.dynamics.models import PaperModel
from swingfree_core.planning.actions import ActionGrid
from swingfree_core.planning.argmax import brute_force_argmax, exact_grid_argmax
from swingfree_core.planning.greedy import FINE_GRID, GreedyPlanner
from swingfree_core.planning.value import PsiBatch, ValueFunction

MODEL = PaperModel()
PSI = ValueFunction([-99000.0, -1320.0, -316000.0, -1060.0])
COARSE = ActionGrid(step=0.5)
MEDIUM = ActionGrid(step=0.25)
PLANAR = ActionGrid((-3.0, -3.0, 0.0), (3.0, 3.0, 0.0), 0.05)
# State scales: near the goal, the sampling box, and far out (high speed, large swing).
SCALE = np.array([1, 1, 1, 3, 3, 3, 0.17, 0.17, 10, 10])


def random_states(n, seed, factor):
    return np.random.default_rng(seed).uniform(-1, 1, (n, 10)) * SCALE * factor


def assert_same_choice(value, grid, states, fast, brute):
    """Same action, or (a tie) the same value to rounding."""
    v_fast = value(MODEL.step(states, grid.values(fast)))
    v_brute = value(MODEL.step(states, grid.values(brute)))
    differ = np.any(fast != brute, axis=1)
    gap = (v_brute - v_fast) / np.maximum(np.abs(v_brute), 1.0)
    assert np.all(gap[differ] < 1e-10), f'{differ.sum()} differ, worst gap {gap.max()}'
    assert np.all(gap > -1e-10), 'the brute force missed a better action'
    return differ.sum()


@pytest.mark.parametrize('grid', [COARSE, MEDIUM, PLANAR], ids=['13^3', '25^3', '121^2'])
@pytest.mark.parametrize('factor', [0.05, 1.0, 5.0], ids=['near', 'box', 'far'])
def test_exact_matches_brute_force_on_thousands_of_states(grid, factor):
    states = random_states(1000, seed=int(factor * 100) + grid.size, factor=factor)
    fast = exact_grid_argmax(PSI, grid, MODEL, states)
    brute = brute_force_argmax(PSI, grid, MODEL, states)
    assert_same_choice(PSI, grid, states, fast, brute)
    if factor == 5.0:  # far out the optimum sits on the grid's boundary
        on_edge = np.any((fast == 0) | (fast == grid.counts - 1), axis=1)
        assert on_edge.mean() > 0.9


def test_exact_matches_brute_force_on_the_fine_grid():
    states = np.concatenate([random_states(8, 1, f) for f in (0.02, 0.3, 1.0, 4.0)])
    fast = exact_grid_argmax(PSI, FINE_GRID, MODEL, states)
    brute = brute_force_argmax(PSI, FINE_GRID, MODEL, states)
    assert_same_choice(PSI, FINE_GRID, states, fast, brute)


def test_scalar_path_matches_the_vectorized_one():
    planner = GreedyPlanner(PSI, FINE_GRID)
    states = np.concatenate([random_states(500, 2, f) for f in (0.02, 0.3, 1.0, 5.0)])
    fast = exact_grid_argmax(PSI, FINE_GRID, MODEL, states)
    scalar = np.array([planner.action_index_one(s) for s in states])
    np.testing.assert_array_equal(scalar, fast)


def test_one_psi_per_state_matches_separate_calls():
    rng = np.random.default_rng(3)
    psi = -np.exp(rng.uniform(np.log([5e4, 5e2, 1e5, 5e2]), np.log([2e5, 3e3, 5e5, 3e3]),
                              (200, 4)))
    states = random_states(200, 4, 1.0)
    batch = exact_grid_argmax(PsiBatch(psi), COARSE, MODEL, states)
    single = np.array([exact_grid_argmax(ValueFunction(p), COARSE, MODEL, s[None])[0]
                       for p, s in zip(psi, states)])
    np.testing.assert_array_equal(batch, single)


@settings(max_examples=200, deadline=None)
@given(psi=st.tuples(*[st.floats(-1e6, -1e-2) for _ in range(4)]),
       state=st.lists(st.floats(-20, 20), min_size=10, max_size=10),
       step=st.sampled_from([0.5, 1.0, 1.5]))
def test_exact_matches_brute_force_for_any_negative_psi(psi, state, step):
    value = ValueFunction(psi)
    grid = ActionGrid(step=step)
    s = np.array(state)[None]
    s[0, 6:8] = np.clip(s[0, 6:8], -1.2, 1.2)  # angles in a physical range
    fast = exact_grid_argmax(value, grid, MODEL, s)
    brute = brute_force_argmax(value, grid, MODEL, s)
    planner = GreedyPlanner(value, grid)
    np.testing.assert_array_equal(planner.action_index_one(s[0]), fast[0])
    assert_same_choice(value, grid, s, fast, brute)
