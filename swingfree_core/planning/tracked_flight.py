"""A reference flown on an affine planning model, tracked by the settle's LQR, in one
compiled loop.

A settle or a minimum-time reference is flown step by step as ``a_k = u_j - K_k (x_k -
x_ref_j)``, clipped to the action limits (:mod:`.min_time`; an LQR settle is the zero
reference), and ended by a knock: the first step whose predicted swing, the reference's own
plus the LQR's linear answer to the deviation, goes beyond the swing cap
(:meth:`.settle_run.SettleRun.step`). In Python each of those steps cost about 28 us, and a
plan from (-20,-20,15) flies 369 of them twice: once to check the reference's swing on the
planning model (:func:`.min_time.flown_peak`), once as the plan itself. Here the step is the
planning models' own compiled affine step, so the flight is the one the Python steps fly,
up to the order of floating-point sums.

Only the two planning models (:class:`~..dynamics.models.PaperModel` and
:class:`~..dynamics.planning_models.PendulumStepModel`) have a compiled step; for any other
model :func:`compiled_kind` is None and the callers step in Python.

States relative to the goal (:mod:`..dynamics.state`); metres, seconds, radians.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..dynamics.models import PaperModel
from ..dynamics.models import _affine as _paper_affine
from ..dynamics.planning_models import PendulumStepModel
from ..dynamics.planning_models import _affine as _pendulum_step_affine
from .settle import KNOCK_SLACK_DEG, SettleResponse

__all__ = ['compiled_kind', 'fly_tracked', 'knocked', 'warm_up']

_KINDS = {PaperModel: 0, PendulumStepModel: 1}


def compiled_kind(model) -> int | None:
    """The compiled step's number for ``model`` (exactly one of the planning models), or
    None."""
    return _KINDS.get(type(model))


def fly_tracked(model, state, reference_actions: np.ndarray, reference_states: np.ndarray,
                gains: np.ndarray, first: int, j0: int, end: int, limit: float,
                knock=None) -> tuple[np.ndarray, np.ndarray, float]:
    """Fly reference steps ``j0 .. end - 1`` from ``state`` (10,) on ``model`` (one with a
    :func:`compiled_kind`), each action clipped to ``limit`` [m/s^2]; reference step ``j`` is
    tracked by ``gains[first + j]``.

    ``knock``: None (fly every step), or ``(swings, tail_peaks, response, cap_rad)`` of the
    reference (:class:`.min_time.MinTimeReference`) and its
    :class:`~.settle.SettleResponse`: before each step after ``j0`` the knock check
    (:func:`knocked`), and the flight stops before the first step it fails.

    Returns the states after each step flown (m, 10), their actions (m, 3) and the largest
    swing amplitude [rad] among those states.
    """
    kind = compiled_kind(model)
    if kind is None:
        raise ValueError(f'{type(model).__name__} has no compiled step')
    x0 = np.ascontiguousarray(state, float)
    load = model.load
    omega2 = load.gravity / load.cable_length
    if knock is None:
        empty3, empty2 = np.zeros((1, 1, 1)), np.zeros((1, 1))
        args = (np.zeros((1, 4)), np.zeros(1), empty2, empty3, np.zeros(1, np.int64), -1.0)
    else:
        swings, peaks, response, cap = knock
        args = (swings, peaks, response.swing_tail_columns, response.tail_rows,
                np.asarray(response.tail_offsets, np.int64),
                cap + math.radians(KNOCK_SLACK_DEG))
    states, actions, peak_sq = _fly(kind, model.tau, load.cable_length, load.gravity, omega2,
                                    x0, reference_actions, reference_states, gains, first,
                                    j0, end, limit, *args)
    return states, actions, math.sqrt(peak_sq)


def knocked(state, j: int, k: int, reference_states: np.ndarray, swings: np.ndarray,
            tail_peaks: np.ndarray, response: SettleResponse, cap_rad: float) -> bool:
    """Whether a knock ends the flight at reference step ``j`` (response step ``k``) from
    ``state`` (10,): the rest of it, the reference's own swing ``swings`` plus the LQR's
    linear answer to the deviation, swings more than :data:`.settle.KNOCK_SLACK_DEG` beyond
    the cap ``cap_rad`` [rad] (``tail_peaks``: the reference's largest swing after each
    step, :attr:`.min_time.MinTimeReference.tail_peaks`)."""
    return bool(_knocked(np.asarray(state, float), j, k, reference_states, swings,
                         tail_peaks, response.swing_tail_columns, response.tail_rows,
                         np.asarray(response.tail_offsets, np.int64),
                         cap_rad + math.radians(KNOCK_SLACK_DEG)))


def warm_up() -> None:
    """Compile the flight (numba; cached on disk after the first time)."""
    for model in (PaperModel(), PendulumStepModel()):
        fly_tracked(model, np.zeros(10), np.zeros((2, 3)), np.zeros((3, 10)),
                    np.zeros((2, 3, 10)), 0, 0, 2, 1.0)


@numba.njit(cache=True)
def _affine(kind, x, tau, length, g):
    if kind == 0:
        return _paper_affine(x, tau, length, g)
    return _pendulum_step_affine(x, tau, length, g)


@numba.njit(cache=True)
def _knocked(x, j, k, ref_states, swings, peaks, columns, rows, offsets, limit_rad):
    """Whether the rest of the flight from ``x`` at reference step ``j`` (response step
    ``k``) swings beyond ``limit_rad`` as predicted: a bound first (the triangle
    inequality), the prediction row by row only where the bound does not decide."""
    bound = peaks[j]
    for c in range(10):
        bound += columns[k, c] * abs(x[c] - ref_states[j, c])
    if bound < limit_rad * (1.0 - 1e-12):
        return False
    limit_sq = limit_rad * limit_rad
    for i in range(offsets[k + 1] - offsets[k]):
        r = offsets[k] + i
        amplitude = 0.0
        for c in range(4):
            acc = swings[j + 1 + i, c]
            for q in range(10):
                acc += rows[r, 3 + c, q] * (x[q] - ref_states[j, q])
            amplitude += acc * acc
        if amplitude > limit_sq:
            return True
    return False


@numba.njit(cache=True)
def _fly(kind, tau, length, g, omega2, x0, ref_actions, ref_states, gains, first, j0, end,
         limit, swings, peaks, columns, rows, offsets, limit_rad):
    m = max(end - j0, 0)
    states = np.empty((m, 10))
    actions = np.empty((m, 3))
    x = x0.copy()
    peak_sq = 0.0
    flown = 0
    for j in range(j0, end):
        k = first + j
        if limit_rad >= 0.0 and j > j0 and _knocked(x, j, k, ref_states, swings, peaks,
                                                    columns, rows, offsets, limit_rad):
            break
        a = np.empty(3)
        for i in range(3):
            acc = ref_actions[j, i]
            for q in range(10):
                acc -= gains[k, i, q] * (x[q] - ref_states[j, q])
            a[i] = min(max(acc, -limit), limit)
        c, B = _affine(kind, x, tau, length, g)
        for i in range(10):
            x[i] = c[i] + B[i, 0] * a[0] + B[i, 1] * a[1] + B[i, 2] * a[2]
        states[flown] = x
        actions[flown] = a
        flown += 1
        swing = x[6] * x[6] + x[7] * x[7] + (x[8] * x[8] + x[9] * x[9]) / omega2
        peak_sq = max(peak_sq, swing)
    return states[:flown], actions[:flown], peak_sq
