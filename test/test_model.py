"""Simulators: linearization, energy, agreement, noise bounds, vectorization."""

import numpy as np
import pytest

from swingfree_core.dynamics.models import NoisyModel, PaperModel, PendulumModel, make_model
from swingfree_core.dynamics.state import (
    LoadParams,
    load_offset,
    make_state,
    swing_angles_from_positions,
)

L, G = 0.62, 9.81


def test_paper_model_linearizes_to_the_linear_pendulum():
    model = PaperModel()
    rng = np.random.default_rng(0)
    for scale in (1e-2, 1e-3):
        eta = rng.uniform(-scale, scale, (200, 2))
        a = np.zeros((200, 3))
        a[:, :2] = rng.uniform(-scale, scale, (200, 2)) * G
        acc = model.swing_acceleration(eta, a)
        linear = np.stack([(-a[:, 1] - G * eta[:, 0]) / L, (-a[:, 0] - G * eta[:, 1]) / L], -1)
        # The remainder is second order: it shrinks 100x when the scale shrinks 10x.
        assert np.max(np.abs(acc - linear)) < 5 * scale**2 * G / L


def test_pendulum_conserves_energy_with_a_still_pivot():
    model = PendulumModel()
    s = make_state(swing=np.radians([25.0, -15.0]), swing_rate=(0.5, 1.0))
    e0 = model.energy(s)
    for _ in range(1500):  # 30 s
        s = model.step(s, np.zeros(3))
    assert abs(model.energy(s) - e0) < 1e-6 * abs(e0)


def test_pendulum_and_paper_models_agree_to_first_order():
    paper, pend = PaperModel(), PendulumModel()
    rng = np.random.default_rng(1)
    errors = []
    for eps in (1e-2, 1e-3):
        s = np.zeros((100, 10))
        s[:, 6:10] = rng.uniform(-1, 1, (100, 4)) * eps
        a = np.zeros((100, 3))
        a[:, :2] = rng.uniform(-1, 1, (100, 2)) * eps * G
        ref = np.max(np.abs(paper.swing_acceleration(s[:, 6:8], a)))
        diff = np.abs(paper.swing_acceleration(s[:, 6:8], a) - pend.swing_acceleration(s, a))
        errors.append(np.max(diff) / ref)
    # The relative difference is itself first order: 10x smaller states, 10x smaller.
    assert errors[0] < 0.05
    assert errors[1] < errors[0] / 5


def test_pendulum_swings_at_the_pendulum_frequency():
    model = PendulumModel()
    s = make_state(swing=(np.radians(1.0), 0.0))
    phis = []
    for _ in range(1000):
        s = model.step(s, np.zeros(3))
        phis.append(s[6])
    crossings = np.flatnonzero(np.diff(np.sign(phis)) != 0)
    period = 2 * np.mean(np.diff(crossings)) * model.tau
    assert period == pytest.approx(2 * np.pi * np.sqrt(L / G), rel=5e-3)


def test_noise_stays_within_its_bound_and_is_seeded():
    clean = PaperModel()
    s = np.random.default_rng(2).uniform(-1, 1, (500, 10))
    a = np.random.default_rng(3).uniform(-3, 3, (500, 3))
    exact = clean.step(s, a)
    noisy = NoisyModel(clean, 0.05, seed=7).step(s, a)
    assert np.all(np.abs(noisy - exact) <= 0.05 * np.abs(exact) + 1e-15)
    assert np.max(np.abs(noisy - exact) / np.abs(exact)) > 0.04  # the noise is really there
    again = NoisyModel(clean, 0.05, seed=7).step(s, a)
    np.testing.assert_array_equal(noisy, again)


@pytest.mark.parametrize('name', ['paper', 'noisy', 'pendulum'])
def test_step_is_vectorized_over_leading_axes(name):
    model = make_model(name)
    s = np.random.default_rng(4).uniform(-0.3, 0.3, (4, 5, 10))
    a = np.random.default_rng(5).uniform(-3, 3, (4, 5, 3))
    out = model.step(s, a)
    assert out.shape == (4, 5, 10)
    if name != 'noisy':
        np.testing.assert_allclose(out[2, 3], model.step(s[2, 3], a[2, 3]), atol=1e-14)
    # One state against many actions broadcasts too.
    assert model.step(s[0, 0], a.reshape(-1, 3)).shape == (20, 10)


def test_paper_affine_form_matches_step():
    model = PaperModel()
    rng = np.random.default_rng(6)
    for _ in range(50):
        s = rng.uniform(-1, 1, 10) * [3, 3, 3, 3, 3, 3, 0.6, 0.6, 5, 5]
        a = rng.uniform(-3, 3, 3)
        c, B = model.affine_one(s)
        np.testing.assert_allclose(np.array(c) + np.array(B) @ a, model.step(s, a), atol=1e-12)


def test_swing_angles_invert_the_load_offset():
    eta = np.random.default_rng(8).uniform(-1.0, 1.0, (100, 2))
    vehicle = np.random.default_rng(9).uniform(-5, 5, (100, 3))
    load = vehicle + load_offset(eta, L)
    np.testing.assert_allclose(swing_angles_from_positions(vehicle, load), eta, atol=1e-12)


def test_bad_load_parameters_are_refused():
    with pytest.raises(ValueError, match='cable_length'):
        LoadParams(cable_length=float('nan'))
    with pytest.raises(ValueError, match='unknown simulator'):
        make_model('rigid')
