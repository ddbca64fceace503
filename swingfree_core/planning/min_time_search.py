"""The minimum-time approach's search (:mod:`.min_time`): the least number of steps at which
the relaxation (the amplitude asked at the knots only, one cone program an axis,
:mod:`.min_time_axis`) is feasible, from a first guess, with tries that each predict it.

Why a prediction: a try that solves for feasibility alone says only yes or no, and a
bisection took four to six of them. A try that solves for the least amplitude at the knots
says how far beyond or within its share the flight of that many steps is, and the
bang-bang part of the time scales with the inverse square root of the amplitude's
acceleration: near the least the prediction is within a step, and a try, one at the
prediction and one a step below it end most searches (``docs/benchmarks.md``).

States relative to the goal (:mod:`..dynamics.state`); metres, seconds, radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..defaults import GRAVITY_M_S2
from .min_time_axis import AxisProgram, lead_and_follower

__all__ = ['AXES', 'RelaxationExcess', 'least_steps', 'predicted_least', 'guess_steps',
           'stopping_time', 'GUESS_TIME_FACTOR', 'GUESS_HALF_PERIODS', 'MODEL_TRIES']

#: The axes of the linearized model: state indices, then the action index. The swing angle
#: and rate are the third and fourth state of each horizontal axis.
AXES = (((0, 3, 7, 9), 0), ((1, 4, 6, 8), 1), ((2, 5), 2))
#: The first stride up of the search [steps] from a try beyond the reach of z or of the
#: action limits (it doubles with every such try).
GALLOP_STEPS = 4
#: Tries of the search that predict the least from their excess before it bisects.
MODEL_TRIES = 4
#: The first try of the search (:func:`guess_steps`), fitted by least squares to the least
#: feasible number of steps of 193 plans (both planning models, budgets 4 to 15 deg, starts
#: up to 35 m away, at rest or moving): the swing is taken in and given back within about
#: 0.8 half periods of the pendulum beyond the double integrator's time.
#: ``bench/min_time_guess.py --seed 4`` fits 0.988 and 0.747 on 98 other plans (the least of
#: the relaxation), where the guess is 3 steps off at the median (the old one, 1.15 times a
#: rest-to-rest time: 16.5) and a search takes 3.7 tries instead of 4.9.
GUESS_TIME_FACTOR = 0.99
GUESS_HALF_PERIODS = 0.78
#: The guess is this many steps short of the fit [steps]. It mattered when an infeasible try
#: cost half a feasible one; with tries that predict the least, 0, 2, 4 and 6 steps short
#: took 3.31, 3.17, 3.27 and 3.20 tries a search over 64 random ones (a scratch run).
GUESS_SHORT_STEPS = 4

#: The least amplitude [rad] taken for none (the solver's tolerance), for an axis whose share
#: of the budget is zero.
_AT_REST_RAD = 1e-7


class RelaxationExcess:
    """How far the relaxation of a number of steps is from feasible (called with it): the
    largest over x and y of the least amplitude at the knots over the axis' share, less one
    (<= 0: feasible; inf: z or an axis cannot reach rest in time). z first: its actions set
    the horizontal axes' pendulum. The axis that bound the last try is solved first, and
    where it is beyond its share the other is not solved (its excess is the lower bound
    then). Where one axis' program is the other's scaled (:meth:`AxisProgram.scale_of`),
    only the larger is solved: the other's excess is at most its own."""

    def __init__(self, axes: list[AxisProgram]) -> None:
        self.axes = axes
        lead, _, r = lead_and_follower(*axes[:2])
        self.horizontal = axes[:2] if r is None else [lead]

    def __call__(self, steps: int) -> float:
        z = self.axes[2].solve(steps)
        if z is None:
            return math.inf
        excess = []
        for axis in self.horizontal:
            least, share = axis.least_amplitude(steps, z[0]), axis.amplitude or 0.0
            if share > 0.0:
                excess.append(least / share - 1.0)
            else:  # an axis at rest at the goal, with no share: it must stay there
                excess.append(0.0 if least <= _AT_REST_RAD else math.inf)
            if excess[-1] > 0.0:
                break
        if len(excess) > 1 and excess[1] > excess[0]:
            self.horizontal = self.horizontal[::-1]
        return max(excess)


def predicted_least(steps: int, excess: float, fixed_steps: float) -> int:
    """The least number of steps whose least amplitude is within the share, predicted from
    one try: ``steps`` less ``fixed_steps`` (the half periods that do not scale) scale as
    the inverse square root of the amplitude, as a bang-bang time does with its
    acceleration ``g tan(share)`` (all of ``steps`` where it is not beyond ``fixed_steps``:
    a flight that short is the swing's, and the prediction at least moves the right way)."""
    fixed = fixed_steps if steps > fixed_steps else 0.0
    scaled = fixed + (steps - fixed) * math.sqrt(max(1.0 + excess, 0.0))
    return math.ceil(scaled - 1e-9)


def least_steps(excess: Callable[[int], float], longest: int, lo: int, guess: int,
                fixed_steps: float) -> int | None:
    """The least number of steps in (``lo``, ``longest``] at which ``excess`` (the axes'
    :class:`RelaxationExcess`) is at most zero (``lo`` steps being known beyond it); None
    where even ``longest`` is not within it.

    Each try predicts the least from its own excess (:func:`predicted_least`, which is
    within a step of it near the least), and the next try is there, within the bracket so
    far: a try above the least, then one a step below it, end most searches, against four
    to six for a bisection on feasibility alone (``docs/benchmarks.md``). A try beyond the
    reach of z or of the action limits (no excess to predict from) doubles its stride up;
    after :data:`MODEL_TRIES` tries so do the tries below the least, and a bracket is
    bisected: an excess unlike the prediction costs a gallop and a bisection at worst."""
    hi: int | None = None
    probe = min(max(guess, lo + 1), longest)
    stride, last, tries = GALLOP_STEPS, None, 0
    while True:
        value, tries = excess(probe), tries + 1
        if value <= 0.0:
            hi = probe
        else:
            lo = probe
        if math.isfinite(value):
            last = (probe, value)
        if hi is not None and hi - lo <= 1:
            return hi
        if hi is None and lo >= longest:
            return None
        top = longest if hi is None else hi - 1
        if last is None or (tries >= MODEL_TRIES and hi is None):
            probe, stride = lo + stride, 2 * stride
        elif hi is not None and tries >= MODEL_TRIES:
            probe = (lo + hi) // 2
        else:
            probe = predicted_least(*last, fixed_steps)
            if probe >= last[0] and last[1] <= 0.0:
                probe = last[0] - 1  # the prediction is the try itself: the step below
        probe = min(max(probe, lo + 1), top)


def stopping_time(p: float, v: float, accel: float) -> float:
    """The least time [s] a double integrator at ``p`` [m] moving at ``v`` [m/s] needs to
    come to rest at zero with ``|a| <= accel`` [m/s^2] (bang-bang)."""
    if p + v * abs(v) / (2.0 * accel) >= 0.0:
        return (v + 2.0 * math.sqrt(max(accel * p + 0.5 * v * v, 0.0))) / accel
    return (-v + 2.0 * math.sqrt(max(0.5 * v * v - accel * p, 0.0))) / accel


def guess_steps(state: np.ndarray, split: tuple[float, float], tau: float, omega: float,
                limit: float) -> int:
    """A first try [steps]: :data:`GUESS_TIME_FACTOR` times the slower horizontal axis'
    bang-bang time (:func:`stopping_time`) at the acceleration that hangs the load at its
    share of the budget, plus :data:`GUESS_HALF_PERIODS` half periods of the pendulum; or
    z's own bang-bang time at ``limit`` [m/s^2], where that is longer; less
    :data:`GUESS_SHORT_STEPS`."""
    t = 0.0
    for (idx, _), share in zip(AXES[:2], split):
        accel = GRAVITY_M_S2 * math.tan(max(share, 1e-3))
        t = max(t, stopping_time(float(state[idx[0]]), float(state[idx[1]]), accel))
    t = GUESS_TIME_FACTOR * t + GUESS_HALF_PERIODS * math.pi / omega
    t = max(t, stopping_time(float(state[2]), float(state[5]), limit) + tau)
    return max(int(math.ceil(t / tau)) - GUESS_SHORT_STEPS, 1)
