"""Baselines: cubic, DP (LQR), ZV/ZVD input shaping."""

import numpy as np
import pytest

from swingfree_core.dynamics.models import PaperModel
from swingfree_core.dynamics.state import make_state, swing_deg
from swingfree_core.evaluation.baselines import (
    LinearModel,
    cubic,
    dp_lqr,
    execute,
    minimum_jerk,
    shaped,
    zv_shaper,
    zvd_shaper,
)
from swingfree_core.evaluation.experiments import hold

START = make_state((-2.0, -2.0, 1.0))


def residual(model, states):
    return float(np.max(swing_deg(hold(model, states[-1][None]))))


def test_cubic_endpoints_and_duration_are_exact():
    controller = cubic(START, 5.0)
    assert controller.steps == 250
    states, actions = execute(controller, PaperModel(), START)
    np.testing.assert_allclose(states[-1, :3], 0.0, atol=1e-4)
    np.testing.assert_allclose(states[-1, 3:6], 0.0, atol=1e-9)
    assert np.max(np.abs(actions)) <= 3.0


def test_cubic_from_a_moving_start_ends_at_rest():
    start = make_state((1.0, -0.5, 0.2), velocity=(0.4, 0.3, -0.2))
    states, _ = execute(cubic(start, 4.0), PaperModel(), start)
    np.testing.assert_allclose(states[-1, :6], 0.0, atol=1e-4)


def test_dp_ends_at_the_goal_with_less_residual_swing_than_cubic():
    model = LinearModel()
    dp_states, dp_actions = execute(dp_lqr(6.0), model, START)
    cubic_states, _ = execute(cubic(START, 6.0), model, START)
    assert np.linalg.norm(dp_states[-1, :3]) < 1e-3
    assert np.linalg.norm(dp_states[-1, 3:6]) < 1e-3
    assert residual(model, dp_states) < 0.2 * residual(model, cubic_states)
    assert np.max(np.abs(dp_actions)) <= 3.0


@pytest.mark.parametrize('shaper', [zv_shaper, zvd_shaper])
def test_shapers_leave_almost_no_residual_swing_on_the_linear_pendulum(shaper):
    model = LinearModel.pendulum()
    states, _ = execute(shaped(START, 4.0, shaper(), name='s'), model, START)
    unshaped, _ = execute(minimum_jerk(START, 4.0), model, START)
    assert residual(model, states) < 0.1
    assert residual(model, unshaped) > 0.5  # the shaper is what removes it
    np.testing.assert_allclose(states[-1, :3], 0.0, atol=1e-3)


def test_shaper_impulses_sum_to_one_at_the_pendulum_half_period():
    amps, times = zv_shaper()
    assert amps.sum() == pytest.approx(1.0)
    assert times[1] == pytest.approx(np.pi * np.sqrt(0.62 / 9.81))
    amps, times = zvd_shaper()
    assert amps.sum() == pytest.approx(1.0) and times[2] == pytest.approx(2 * times[1])


def test_a_shaped_move_too_fast_for_the_limits_is_refused():
    with pytest.raises(ValueError, match='exceeds 3'):
        shaped(make_state((-20.0, 0.0, 0.0)), 3.0, zv_shaper())
    with pytest.raises(ValueError, match='shorter than the shaper'):
        shaped(START, 0.5, zvd_shaper())
