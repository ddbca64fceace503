"""Timing several kinds of call side by side: each round calls every kind once with the same
random setpoint, so that the machine's noise falls on all alike (the benches of per-message
costs share it)."""

import time

import numpy as np


def time_interleaved(kinds: dict, n: int, t0: float = 1000.0) -> dict:
    """``{name: {'p50_us', 'p99_us'}}`` of ``n`` rounds; every kind is called as
    ``f(p, v, a, t)`` with a random position, velocity, acceleration (3,) and a time [s]
    20 ms after the last round's. The first tenth of the rounds warms up and is left out."""
    rng = np.random.default_rng(0)
    samples = {name: [] for name in kinds}
    for k in range(n):
        p, v, a = rng.normal(0, 1, 3), rng.normal(0, 1, 3), rng.normal(0, 1, 3)
        t = t0 + 0.02 * k
        for name, f in kinds.items():
            start = time.perf_counter()
            f(p, v, a, t)
            samples[name].append(time.perf_counter() - start)
    out = {}
    for name, s in samples.items():
        us = np.array(s[n // 10:]) * 1e6
        out[name] = {'p50_us': round(float(np.median(us)), 2),
                     'p99_us': round(float(np.percentile(us, 99)), 2)}
    return out
