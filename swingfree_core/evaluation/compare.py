"""``swingfree compare``: how the load really swung against what the plan predicted (Fig. 9).

From one flight of a log:

* **flown**: load angles from the logged vehicle and load poses (vehicle interpolated at each
  load stamp), from the plan's start to the end of the log or 3 s after the plan's end;
* **predicted**: load angles from the logged planned path and predicted load path; its
  residual swing is simulated by holding position on the paper model from the plan's end;
* **cubic** and **DP** baselines of the plan's duration from the plan's start state,
  simulated on the paper model;
* **estimate**: the node's own swing filter (``swing/estimate``), if the log has it.

Times are seconds from the plan's start; swing is ``|eta|`` in degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import CABLE_LENGTH_M, HOLD_S
from ..dynamics.models import PaperModel
from ..dynamics.state import (
    ETA,
    LoadParams,
    P,
    angles_swing_deg,
    swing_angles_from_positions,
    swing_deg,
)
from ..logs.reader import FlightLog, LogError
from ..planning.arrival import ArrivalRule
from ..planning.summary import TrajectorySummary
from .baselines import cubic, dp_lqr, execute
from .experiments import hold

__all__ = ['FlightComparison', 'compare_flight']


@dataclass
class Series:
    """A trajectory to plot: times (n,) [s], vehicle positions (n, 3) [m], angles (n, 2)."""

    t: np.ndarray
    position: np.ndarray
    eta: np.ndarray

    @property
    def swing_deg(self) -> np.ndarray:
        return angles_swing_deg(self.eta)


@dataclass
class FlightComparison:
    summary: dict
    series: dict  # name -> Series
    goal: np.ndarray
    notes: list


def _round(x):
    return None if x is None or not np.isfinite(x) else round(float(x), 4)


_COMPARED = ('max_swing_deg', 'residual_swing_deg', 'arrival_time_s')


def _compared(summary: TrajectorySummary) -> dict:
    """The figures ``compare`` reports of each trajectory, rounded to 0.1 mdeg / 0.1 ms."""
    return summary.as_dict(*_COMPARED, digits={key: 4 for key in _COMPARED})


def _window_max(series: Series, t0: float, t1: float):
    mask = (series.t >= t0) & (series.t <= t1)
    return float(np.max(series.swing_deg[mask])) if mask.any() else None


def _flown_series(log: FlightLog, t_start: float) -> Series | None:
    if len(log.vehicle) < 2 or len(log.load) < 1:
        return None
    tv, pv = log.vehicle[:, 0], log.vehicle[:, 1:]
    tl, pl = log.load[:, 0], log.load[:, 1:]
    inside = (tl >= tv[0]) & (tl <= tv[-1])
    tl, pl = tl[inside], pl[inside]
    pv_at = np.stack([np.interp(tl, tv, pv[:, k]) for k in range(3)], axis=-1)
    return Series(tl - t_start, pv_at, swing_angles_from_positions(pv_at, pl))


def _flown_arrival(flown: Series, goal: np.ndarray, rule: ArrivalRule) -> float | None:
    """First time the measured vehicle is within the arrival radius, slower than the rule's
    speed, and stays within the radius to the end of the log (velocity by central differences
    over a 5-sample moving average). The load is left out: what it does after arrival is the
    residual swing, reported on its own."""
    if len(flown.t) < 7:
        return None
    kernel = np.ones(5) / 5.0

    def smooth(x):
        return np.stack([np.convolve(x[:, k], kernel, mode='same') for k in range(x.shape[1])],
                        axis=-1)

    p = flown.position - goal
    v = np.gradient(smooth(flown.position), flown.t, axis=0)
    eta_dot = np.gradient(smooth(flown.eta), flown.t, axis=0)
    states = np.concatenate([p, v, flown.eta, eta_dot], axis=1)
    ok = rule.arrived(states)
    ok[:3] = ok[-3:] = False  # edges of the moving average
    inside = np.linalg.norm(p, axis=1) <= rule.radius
    # Arrived: slow inside the radius, and never outside it again in the log.
    last_out = np.flatnonzero(~inside & (flown.t > 0))
    after = last_out[-1] + 1 if last_out.size else 0
    idx = np.flatnonzero(ok & (flown.t > 0) & (np.arange(len(ok)) >= after))
    return float(flown.t[idx[0]]) if idx.size else None


def _rates(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Time derivative, second-order accurate at the ends too (a start at rest stays at
    rest: the first step of a plan moves by ``a tau^2 / 2`` only)."""
    if len(t) < 3:
        return np.zeros_like(x)
    return np.gradient(x, t, axis=0, edge_order=2)


def compare_flight(log: FlightLog, plan_index: int = -1,
                   load: LoadParams | None = None) -> FlightComparison:
    """Compare one planned flight of ``log`` (default: the last) with what was flown."""
    if not log.paths:
        raise LogError(f'{log.source}: no flight in this log (no planned_path message)')
    notes = list(log.problems)
    if load is None:
        load = LoadParams(cable_length=float(log.metadata.get('cable_length', CABLE_LENGTH_M)))
    t_start, path_t, path_p = log.paths[plan_index]
    goal = path_p[-1]
    duration = float(path_t[-1] - path_t[0])
    rel_t = path_t - t_start
    tau = float(np.median(np.diff(path_t))) if len(path_t) > 1 else 0.02
    model = PaperModel(load, tau=tau)

    # Predicted: the plan's vehicle path and its predicted load path.
    load_paths = [lp for lp in log.load_paths if abs(lp[0] - t_start) < 1e-6]
    if load_paths and len(load_paths[-1][2]) == len(path_p):
        eta_pred = swing_angles_from_positions(path_p, load_paths[-1][2])
    else:
        notes.append('no predicted_load_path for this plan: predicted swing unknown')
        eta_pred = np.zeros((len(path_p), 2))
    predicted = Series(rel_t, path_p, eta_pred)
    v_pred, rate_pred = _rates(path_t, path_p), _rates(path_t, eta_pred)
    start = np.concatenate([path_p[0] - goal, v_pred[0], eta_pred[0], rate_pred[0]])
    end = np.concatenate([path_p[-1] - goal, v_pred[-1], eta_pred[-1], rate_pred[-1]])
    pred_hold = hold(model, end[None])[:, 0]

    series = {'predicted': predicted}
    summary = {'source': log.source, 'plan_start': t_start, 'plan_duration_s': round(duration, 3),
               'goal': [round(float(x), 4) for x in goal], 'truncated': log.truncated,
               'predicted': _compared(TrajectorySummary(
                   max_swing_deg=float(np.max(predicted.swing_deg)),
                   residual_swing_deg=float(np.max(swing_deg(pred_hold))),
                   arrival_time_s=duration))}

    flown = _flown_series(log, t_start)
    rule = ArrivalRule.for_load(load)
    vehicle_rule = ArrivalRule(rule.radius, rule.speed, swing_deg=180.0)
    if flown is None:
        notes.append('no vehicle/load poses: nothing flown to compare')
        summary['flown'] = _compared(TrajectorySummary())
        summary['swing_rms_error_deg'] = summary['swing_correlation'] = None
    else:
        series['flown'] = flown
        residual = _window_max(flown, duration, duration + HOLD_S)
        if flown.t[-1] < duration + HOLD_S - 0.1:
            notes.append(f'log ends {max(flown.t[-1] - duration, 0):.2f} s after the plan: '
                         'residual swing over that much only')
        summary['flown'] = _compared(TrajectorySummary(
            max_swing_deg=_window_max(flown, 0.0, duration), residual_swing_deg=residual,
            arrival_time_s=_flown_arrival(flown, goal, vehicle_rule)))
        inside = (rel_t >= flown.t[0]) & (rel_t <= flown.t[-1])
        if inside.sum() >= 3:
            flown_at = np.interp(rel_t[inside], flown.t, flown.swing_deg)
            pred = predicted.swing_deg[inside]
            summary['swing_rms_error_deg'] = _round(np.sqrt(np.mean((flown_at - pred) ** 2)))
            corr = np.corrcoef(flown_at, pred)[0, 1] if np.std(flown_at) > 0 and \
                np.std(pred) > 0 else float('nan')
            summary['swing_correlation'] = _round(corr)
        else:
            notes.append('the poses do not overlap the plan: no error or correlation')
            summary['swing_rms_error_deg'] = summary['swing_correlation'] = None

    estimate = log.swing_estimate
    if len(estimate):  # the node's filter, for the plot against what mocap measured
        inside = (estimate[:, 0] >= t_start) & (estimate[:, 0] <= t_start + duration + HOLD_S)
        est = estimate[inside]
        series['estimate'] = Series(est[:, 0] - t_start, np.full((len(est), 3), np.nan),
                                    est[:, 1:3])
        if flown is not None and len(est) > 2:
            flown_eta = np.stack([np.interp(est[:, 0] - t_start, flown.t, flown.eta[:, k])
                                  for k in range(2)], axis=-1)
            summary['estimate_rms_error_deg'] = _round(np.degrees(np.sqrt(np.mean(
                np.sum((flown_eta - est[:, 1:3]) ** 2, axis=1)))))
    for name, controller in (('cubic', cubic(start, duration, tau)),
                             ('dp', dp_lqr(duration, model))):
        states, _ = execute(controller, model, start)
        held = hold(model, states[-1][None])[:, 0]
        t = np.arange(len(states)) * tau
        series[name] = Series(t, states[:, P] + goal, states[:, ETA])
        summary[name] = _compared(TrajectorySummary.of_states(
            states, tau, bool(rule.arrived(states[-1])), held))
    summary['notes'] = notes
    return FlightComparison(summary, series, goal, notes)
