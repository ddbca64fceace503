"""The simulated mocap channel's outages: which captures go dark, and bad requests."""

import math

import numpy as np
import pytest

from swingfree_core.dynamics.mocap import MocapChannel

RATE = 100.0  # [Hz]


def delivered(channel: MocapChannel, t0: float, t1: float, outages=()) -> np.ndarray:
    """Stamps delivered while capturing at RATE from t0 to t1 [s]; ``outages``: (at, start,
    duration) requests made when the capture clock reaches ``at``."""
    pending = sorted(outages)
    stamps = []
    for k in range(int(round((t1 - t0) * RATE))):
        now = t0 + k / RATE
        while pending and pending[0][0] <= now + 1e-9:
            _, start, duration = pending.pop(0)
            channel.outage(start, duration)
        channel.capture(now, np.zeros(3), np.ones(3))
        stamps += [s for s, _, _ in channel.deliver(now)]
    return np.array(stamps)


def test_an_outage_drops_exactly_the_captures_in_its_window():
    stamps = delivered(MocapChannel(), 10.0, 14.0, [(11.0, 11.0, 1.5)])
    assert not np.any((stamps >= 11.0 - 1e-9) & (stamps < 12.5 - 1e-9))
    assert len(stamps) == 400 - 150
    assert np.max(np.diff(stamps)) == pytest.approx(1.5 + 1 / RATE)


def test_captures_made_before_an_outage_are_still_delivered_late():
    # 80 ms latency: what was captured before the cameras went dark is still on its way.
    stamps = delivered(MocapChannel(latency=0.08), 10.0, 13.0, [(11.0, 11.0, 1.0)])
    assert np.any((stamps > 10.9) & (stamps < 11.0))
    assert not np.any((stamps >= 11.0 - 1e-9) & (stamps < 12.0 - 1e-9))


@pytest.mark.parametrize('second, dark', [
    ((11.5, 1.0), (11.0, 12.5)),   # overlapping: extended
    ((10.8, 0.3), (10.8, 12.0)),   # overlapping from before: extended back
    ((13.0, 0.5), (13.0, 13.5)),   # after the first ended: replaces it
])
def test_outages_that_overlap_merge_and_later_ones_replace(second, dark):
    channel = MocapChannel()
    channel.outage(11.0, 1.0)
    channel.outage(*second)
    assert (channel.dark_from, channel.dark_until) == pytest.approx(dark)


def test_an_outage_of_zero_seconds_drops_nothing():
    stamps = delivered(MocapChannel(), 10.0, 12.0, [(11.0, 11.0, 0.0)])
    assert len(stamps) == 200


@pytest.mark.parametrize('start, duration', [(math.nan, 1.0), (0.0, math.inf), (0.0, -0.5),
                                             (math.inf, 1.0)])
def test_a_bad_outage_is_refused_and_changes_nothing(start, duration):
    channel = MocapChannel()
    channel.outage(5.0, 1.0)
    with pytest.raises(ValueError, match='outage needs'):
        channel.outage(start, duration)
    assert (channel.dark_from, channel.dark_until) == (5.0, 6.0)
