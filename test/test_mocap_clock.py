"""Mocap stamp sanity: future, backwards, duplicated and clock-stepped stamps never freeze the
estimate, never enter it when bogus, and are counted."""

import numpy as np
import pytest

from swingfree_core.dynamics.estimation import MocapStateEstimator, StateUnavailable
from swingfree_core.dynamics.mocap_clock import MocapClock
from swingfree_core.dynamics.state import load_offset

RATE = 100.0


def feed(est, t_node, stamp, p=(1.0, 2.0, 1.0), eta=(0.02, -0.01)):
    p = np.asarray(p, float)
    a = est.add_vehicle(stamp, p, now=t_node)
    b = est.add_load(stamp, p + load_offset(np.asarray(eta), 0.62), now=t_node)
    return bool(a), bool(b)


def stream(est, t0, seconds, stamp_offset=0.0, latency=0.0):
    t = t0
    for _ in range(int(seconds * RATE)):
        feed(est, t + latency, t + stamp_offset)
        t += 1.0 / RATE
    return t


@pytest.mark.parametrize('ahead', [0.2, 100.0, 1e6])
def test_one_pose_from_the_future_is_refused_and_changes_nothing(ahead):
    est = MocapStateEstimator()
    t = stream(est, 50.0, 0.5)
    before = est.state(t, 0.1)
    assert feed(est, t, t + ahead, p=(9.0, 9.0, 9.0)) == (False, False)
    assert est.clock.refused['future'] == 2
    # Real poses keep coming in and keep the estimate live; nothing of the bogus one is in it.
    t2 = stream(est, t, 0.3)
    state = est.state(t2, 0.1)
    np.testing.assert_allclose(state[:3], before[:3], atol=1e-9)
    assert 0.0 <= est.age(t2) < 0.02


def test_a_second_publisher_interleaving_bogus_stamps_is_refused_throughout():
    est = MocapStateEstimator()
    t, rng = 10.0, np.random.default_rng(3)
    for _ in range(300):
        feed(est, t, t)
        bogus = t + rng.choice([-100.0, -0.5, 30.0, 1e3])
        feed(est, t, bogus, p=(-5.0, 5.0, 0.0))
        t += 0.01
    state = est.state(t, 0.1)
    np.testing.assert_allclose(state[:3], (1.0, 2.0, 1.0))
    assert est.clock.resyncs == 0
    assert est.clock.refused['future'] + est.clock.refused['backwards'] == 600


def test_duplicated_and_reordered_stamps_are_refused():
    est = MocapStateEstimator()
    t = stream(est, 5.0, 0.2)
    assert feed(est, t, t - 0.01) == (False, False)
    assert feed(est, t, t - 1.0 / RATE - 1e-12) == (False, False)
    assert est.clock.refused['backwards'] == 4


@pytest.mark.parametrize('step', [-100.0, -2.0, 3.0, 1e4])
def test_a_clock_step_on_the_mocap_host_recovers_within_the_resync_time(step):
    """Stamps jump by ``step`` and stay there: refused (backwards or future) until the clock
    re-anchors, then the estimate follows the poses again."""
    est = MocapStateEstimator(clock=MocapClock(resync_after=0.5))
    t = stream(est, 100.0, 0.5)
    accepted_at = None
    for k in range(200):
        now = t + k / RATE
        ok = feed(est, now, now + step, p=(1.5, 2.0, 1.0))
        if all(ok) and accepted_at is None:
            accepted_at = now
    assert accepted_at is not None and accepted_at - t <= 0.5 + 2.0 / RATE
    assert est.clock.resyncs == 1
    assert est.clock.offset == pytest.approx(-step, abs=1e-6)
    state = est.state(t + 2.0, 0.1)
    np.testing.assert_allclose(state[:3], (1.5, 2.0, 1.0))


def test_unsynchronized_clocks_are_measured_instead_of_looking_stale_forever():
    """The mocap host's clock runs 30 s behind the node's: its poses would be 30 s old."""
    est = MocapStateEstimator()
    t = stream(est, 200.0, 1.5, stamp_offset=-30.0)
    assert est.clock.resyncs == 1 and est.clock.offset == pytest.approx(30.0, abs=0.02)
    assert est.age(t) < 0.02
    est.state(t, 0.1)


def test_ordinary_latency_is_not_a_clock_offset():
    est = MocapStateEstimator()
    t = stream(est, 0.0, 2.0, latency=0.04)
    assert est.clock.resyncs == 0 and est.clock.offset == 0.0
    assert est.age(t + 0.04) == pytest.approx(0.05, abs=1e-6)


def test_a_dropout_longer_than_the_resync_time_is_stale_then_live_again():
    est = MocapStateEstimator()
    t = stream(est, 0.0, 0.5)
    with pytest.raises(StateUnavailable, match='stale'):
        est.state(t + 2.0, 0.1)
    t2 = stream(est, t + 2.0, 0.2)
    est.state(t2, 0.1)
    assert est.clock.resyncs == 0


def test_non_finite_stamps_and_positions_are_refused_and_counted():
    est = MocapStateEstimator()
    stream(est, 0.0, 0.1)
    assert not est.add_vehicle(float('nan'), (0, 0, 0), now=0.2)
    assert not est.add_vehicle(float('inf'), (0, 0, 0), now=0.2)
    assert not est.add_vehicle(0.2, (np.nan, 0, 0), now=0.2)
    assert est.clock.refused['not finite'] == 2 and est.refused_positions == 1
