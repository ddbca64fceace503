"""Lag and noise of the swing estimators, against the tracking vehicle's rigid pendulum.

The vehicle flies a figure of eight (setpoints at 50 Hz, commanded accelerations fed to the
filter) with the load swinging; the mocap runs at 100 or 1000 Hz with 0 or 1 mm of noise and
0 or 20 ms of latency. At every tick each estimator gives the swing at the tick's time:

* ``kalman``: the node's filter (``swingfree_core.dynamics.kalman``), predicted to the tick;
* ``window``: the least-squares estimator (50 ms slopes) from the latest poses.

Reported, over 20 s after a 1 s start: the error of the angles and rates (median and 99th
percentile of |error|), and the lag: the time shift that best aligns the estimated rates
with the true ones (cross-correlation, 1 ms resolution).

    python bench/estimator.py
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from test_kalman import fly  # noqa: E402


def lag_ms(t: np.ndarray, estimate: np.ndarray, truth: np.ndarray) -> float:
    """Shift [ms] of ``estimate`` behind ``truth`` that maximizes their correlation."""
    grid = np.arange(t[0], t[-1], 0.001)
    e = np.interp(grid, t, estimate) - np.mean(estimate)
    x = np.interp(grid, t, truth) - np.mean(truth)
    shifts = range(-100, 101)
    scores = [np.dot(e[100 + s:len(e) - 100 + s], x[100:len(x) - 100]) for s in shifts]
    return float(list(shifts)[int(np.argmax(scores))])


def main() -> None:
    rows = []
    for rate in (100.0, 1000.0):
        for noise in (0.0, 0.001):
            for latency in (0.0, 0.02):
                _, out = fly(noise=noise, latency=latency, rate=rate, seconds=21.0, seed=1)
                t = np.array([o[0] for o in out])
                truth = np.array([o[2][6:10] for o in out])
                for name, k in (('kalman', 1), ('window', 3)):
                    ok = [i for i, o in enumerate(out) if o[k] is not None]
                    est = np.array([out[i][k][6:10] for i in ok])
                    err = np.degrees(np.abs(est - truth[ok]))
                    rows.append({
                        'mocap_hz': rate, 'noise_mm': noise * 1e3, 'latency_ms': latency * 1e3,
                        'estimator': name,
                        'angle_err_deg_p50': round(float(np.median(err[:, :2])), 4),
                        'angle_err_deg_p99': round(float(np.percentile(err[:, :2], 99)), 4),
                        'rate_err_deg_s_p50': round(float(np.median(err[:, 2:])), 3),
                        'rate_err_deg_s_p99': round(float(np.percentile(err[:, 2:], 99)), 3),
                        'rate_lag_ms': lag_ms(t[ok], est[:, 3], truth[ok, 3]),
                    })
                    print(json.dumps(rows[-1]), flush=True)
    assert all(math.isfinite(r['rate_err_deg_s_p99']) for r in rows)


if __name__ == '__main__':
    main()
