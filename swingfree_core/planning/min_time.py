"""The minimum-time approach: the fastest flight to rest at the goal within the swing budget,
on the planning model linearized at hover, tracked by the settle's LQR.

Why: a finite-horizon LQR (the DP baseline, the terminal settle) minimizes a quadratic cost,
not the largest swing; a greedy policy sees one step ahead. The trajectory that reaches the
goal soonest with its swing amplitude within a budget rides that budget: it puts the load at
the budget's angle, accelerates with it there, lets it swing across in a half period, and
brakes with it at the budget's angle on the other side. From (-2,-2,1) under 8 deg it
arrives in 3.40 s on the paper model; DP, flown that long, swings 10.1 deg
(``docs/results.md``).

How: about hover the linearized model is three independent axes, x (``p_x, v_x, theta,
theta_dot``), y (``p_y, v_y, phi, phi_dot``) and z (``p_z, v_z``). The budget ``b`` is
shared between the horizontal axes, ``b_x^2 + b_y^2 = b^2``, so that each axis' amplitude
``sqrt(eta_i^2 + eta_dot_i^2 / omega^2) <= b_i`` keeps the whole amplitude within ``b``.
For a number of steps ``n`` each axis is then a second-order cone program (Clarabel,
:mod:`.min_time_axis`): reach rest at step ``n`` with actions piecewise linear between knots,
every action within the limits and every amplitude within its share, at least effort and
jerk. z is solved first: its actions scale the horizontal pendulums' stiffness along the
way (:class:`Linearization`). Feasibility grows with ``n`` (but for the odd step the grid of
knots makes), so a search from a guess finds the least one (:mod:`.min_time_search`: each
try predicts the least). The search's tries ask the amplitude at the knots only, one
program an axis: a relaxation, so one step short of its least no flight is feasible either
way. The whole program, which asks the amplitude wherever its solution broke it between the
knots too (up to seven programs an axis), is solved for the reference only,
:data:`SLACK_STEPS` after that least (or the first feasible a step apart after it).
Searching the whole program instead cost 1.3-3 times as much, for references within 3
steps of these (``docs/benchmarks.md``).

It is flown as a reference: ``a_k = u_k - K_k (x_k - x_ref_k)``, with the gains of the
settle's LQR for the same time to go, so what the linearization misses (the pendulum's
nonlinearity, the grid of time) is fed back. Before it is accepted it is flown once on the
planning model itself; if the budget does not hold there it is solved again at its own
length for a share of the budget smaller in proportion, and if that does not hold either,
planned again (a search) for a smaller share.

States relative to the goal (:mod:`..dynamics.state`); metres, seconds, radians.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..defaults import ACTION_LIMIT_M_S2
from ..dynamics.protocol import Dynamics
from .arrival import swing_amplitude_sq_one
from .min_time_axis import AxisProgram, lead_and_follower
from .min_time_layout import KNOT_STEPS
from .min_time_search import AXES, GUESS_HALF_PERIODS, RelaxationExcess, guess_steps, least_steps
from .settle import linearize
from .tracked_flight import compiled_kind, fly_tracked

__all__ = ['MinTimeReference', 'Linearization', 'min_time_reference', 'tracking_action',
           'flown_peak', 'axis_split', 'FIRST_MARGIN', 'MARGIN_TRIES', 'RESHARE_AIM', 'AXES']

#: The share of the budget a reference is first planned for. Where the planning model, flown
#: along it, swings beyond the budget (the linearization misses a little), it is solved
#: again at its length (:data:`RESHARE_AIM`), and where that fails planned again for a share
#: smaller in proportion, at most :data:`MARGIN_TRIES` times in all.
FIRST_MARGIN = 0.99
MARGIN_TRIES = 4
#: Where a reference's flight breaks the budget, it is first solved again at its own length
#: for its share times ``RESHARE_AIM * budget / flown swing``: the flight then swings about
#: this share of the budget. From (-20,-20,15) under 15 deg on the paper model the flight
#: swung 0.22% beyond; solved so it swings 0.999 of the budget in 366 steps, where planning
#: again for a smaller share took a whole search and flew 369 (``docs/benchmarks.md``).
RESHARE_AIM = 0.999
#: What each axis' budget share must leave above its own swing at the start (the cone is
#: asked of every step from the first on).
_START_SHARE = 1.05
#: A reference is planned this many steps longer than the least feasible, the freedom the
#: jerk weight (:data:`.min_time_layout.JERK_WEIGHT`) needs to brake smoothly.
SLACK_STEPS = 5
#: How many numbers of steps from the least plus :data:`SLACK_STEPS` on the whole program
#: is tried at, a step apart, before the plan gives up (the greedy approach flies).
REFERENCE_TRIES = 4


@dataclass(frozen=True)
class MinTimeReference:
    """A reference to rest at the goal: ``actions`` (n, 3) [m/s^2] and the linearized
    model's ``states`` (n + 1, 10) along it (``states[0]`` the start, ``states[n]`` zero).
    ``swings`` (n + 1, 4) is its swing ``(eta, eta_dot / omega)`` [rad], whose norm is the
    free-pendulum amplitude; ``planned_swing`` [rad] the budget it was planned for (a share
    of the budget asked for)."""

    actions: np.ndarray
    states: np.ndarray
    swings: np.ndarray
    planned_swing: float = math.nan

    @property
    def steps(self) -> int:
        return len(self.actions)

    @classmethod
    def of(cls, actions: np.ndarray, states: np.ndarray, omega: float,
           planned_swing: float = math.nan) -> 'MinTimeReference':
        scale = np.array([1.0, 1.0, 1.0 / omega, 1.0 / omega])
        return cls(actions, states, states[:, 6:10] * scale, planned_swing)

    @functools.cached_property
    def tail_peaks(self) -> np.ndarray:
        """(n + 1,): the largest swing amplitude [rad] of the reference after each step
        ``j`` (0 after the last)."""
        norms = np.linalg.norm(self.swings, axis=1)
        return np.r_[np.maximum.accumulate(norms[::-1])[::-1][1:], 0.0]


def axis_split(state, swing_rad: float, omega: float) -> tuple[float, float] | None:
    """The budget's shares ``(b_x, b_y)`` [rad], ``b_x^2 + b_y^2 = swing_rad^2``: first what
    each axis' swing at the start needs (its amplitude, 5% over), the rest in proportion to
    the squared way each axis has to go (``|p_i| + 0.5 s |v_i|``). None where the start's
    swing leaves nothing to share."""
    x = np.asarray(state, float)
    need = np.array([math.hypot(x[7], x[9] / omega), math.hypot(x[6], x[8] / omega)])
    need = (_START_SHARE * need) ** 2
    rest = swing_rad ** 2 - need.sum()
    if rest <= 0.0:
        return None
    way = np.abs(x[0:2]) + 0.5 * np.abs(x[3:5])
    share = way ** 2 / max(float(np.sum(way ** 2)), 1e-12) if way.any() else np.full(2, 0.5)
    bx, by = np.sqrt(need + rest * share)
    return float(bx), float(by)


def _solve_all(axes: list[AxisProgram], steps: int, knots_only: bool = False) -> list | None:
    """Every axis' flight of ``steps`` steps, z first (its actions set the horizontal axes'
    pendulum), or None where one is infeasible. Where one horizontal axis' program is the
    other's scaled (:meth:`AxisProgram.scale_of`: a start whose horizontal state lies along
    one line, as from rest), the larger is solved and the other's flight is its scaled copy
    (where that keeps off the action limit). ``knots_only``: the horizontal axes'
    amplitude asked at the knots only (:meth:`AxisProgram.solve`): the relaxation whose
    least number of steps the search finds (its own tries solve for the least amplitude,
    :class:`.min_time_search.RelaxationExcess`)."""
    z = axes[2].solve(steps)
    if z is None:
        return None
    lead, follower, r = lead_and_follower(*axes[:2])
    led = lead.solve(steps, z[0], knots_only)
    if led is None:
        return None
    followed = None if r is None else lead.scaled_flight(r, led)
    if followed is None:
        # The follower's cut rounds start from the blocks where the lead binds: the two
        # bind over about the same stretch, so it needs one round where it took three.
        also = None if knots_only else lead.binding_steps(led[1])
        followed = follower.solve(steps, z[0], knots_only, also)
        if followed is None:
            return None
    return [led, followed, z] if lead is axes[0] else [followed, led, z]


@dataclass(frozen=True)
class Linearization:
    """The planning model about hover: ``x' = (A + u_z dA) x + B u``. The vertical action
    ``u_z`` [m/s^2] scales the pendulum's stiffness (the paper's equations take ``g - u_z``,
    the pendulum's ``g + u_z``), exactly affinely on both planning models."""

    A: np.ndarray
    dA: np.ndarray
    B: np.ndarray

    @classmethod
    def of(cls, model: Dynamics) -> 'Linearization':
        """``model``'s linearization: :func:`.settle.linearize`'s ``A`` and ``B``, and ``dA``
        as the change of ``A`` under a vertical action of 1 m/s^2."""
        A, B = linearize(model)  # type: ignore[arg-type]
        zero, up, eps = np.zeros(10), np.array([0.0, 0.0, 1.0]), 1e-6
        base = model.step(zero, up)
        A_up = np.stack([(model.step(zero + eps * e, up) - base) / eps for e in np.eye(10)],
                        axis=-1)
        return cls(A, A_up - A, B)


def _axes(lin: Linearization, state: np.ndarray, split: tuple[float, float], limit: float,
          omega: float, knot_steps: int) -> list[AxisProgram]:
    """The programs of the axes :data:`AXES` from ``state`` under the budget's shares
    ``split`` [rad] (z has none)."""
    axes = []
    for (idx, u), amplitude in zip(AXES, (*split, None)):
        sel = np.ix_(list(idx), list(idx))
        axes.append(AxisProgram(lin.A[sel], lin.dA[sel], lin.B[list(idx), u], state[list(idx)],
                                amplitude, limit, omega, knot_steps))
    return axes


def _reference(solutions: list, steps: int, omega: float, split: tuple[float, float]
               ) -> MinTimeReference:
    """The reference of the axes' solutions (:func:`_solve_all`) of ``steps`` steps."""
    actions = np.zeros((steps, 3))
    states = np.zeros((steps + 1, 10))
    for (idx, u), (a, x) in zip(AXES, solutions):
        actions[:, u] = a
        states[:, list(idx)] = x
    return MinTimeReference.of(actions, states, omega, math.hypot(*split))


def _plan(lin: Linearization, state: np.ndarray, split: tuple[float, float],
          longest: int, limit: float, omega: float, tau: float, lo: int = 0,
          knot_steps: int = KNOT_STEPS) -> tuple[int, MinTimeReference] | None:
    """The least feasible number of steps above ``lo`` and the reference :data:`SLACK_STEPS`
    longer (or at the least, where that is beyond ``longest`` or not feasible)."""
    axes = _axes(lin, state, split, limit, omega, knot_steps)
    guess = guess_steps(state, split, tau, omega, limit) if lo == 0 else lo + 1
    least = least_steps(RelaxationExcess(axes), longest, lo, guess,
                         GUESS_HALF_PERIODS * math.pi / omega / tau)
    if least is None:
        return None
    first = min(least + SLACK_STEPS, longest)
    for steps in range(first, min(first + REFERENCE_TRIES, longest + 1)):
        solutions = _solve_all(axes, steps)
        if solutions is not None:
            break
    else:
        return None
    return least, _reference(solutions, steps, omega, split)


def _decoupled(lin: Linearization) -> bool:
    """Whether the linearization is the three independent axes :data:`AXES` assumes."""
    mask = np.zeros((10, 10), bool)
    bmask = np.zeros((10, 3), bool)
    for idx, u in AXES:
        mask[np.ix_(list(idx), list(idx))] = True
        bmask[list(idx), u] = True
    return bool(np.all(lin.A[~mask] == 0.0) and np.all(lin.dA[~mask] == 0.0)
                and np.all(lin.B[~bmask] == 0.0))


def min_time_reference(state, swing_rad: float, model: Dynamics, lin: Linearization,
                       gains: np.ndarray, limit: float, knot_steps: int = KNOT_STEPS
                       ) -> MinTimeReference | None:
    """The minimum-time reference from ``state`` (10,) to rest at the goal, at most
    ``len(gains)`` steps long, its swing amplitude within ``swing_rad`` [rad] and every
    action component within ``limit`` [m/s^2] on the linearized model ``lin``, and
    within ``swing_rad`` when ``model`` (the planning model) flies it tracked by ``gains``
    (the settle's LQR, whose last steps are those of a shorter settle). None where none is.
    ``knot_steps``: the steps between the knots of the piecewise linear actions
    (:mod:`.min_time_axis`; 1: free actions at every step).
    """
    if not _decoupled(lin):
        raise ValueError('the minimum-time approach needs a linearization whose x, y and z '
                         'axes are independent')
    x0 = np.asarray(state, float)
    load = model.load
    omega = math.sqrt(load.gravity / load.cable_length)
    least, margin = 0, FIRST_MARGIN
    for _ in range(MARGIN_TRIES):  # a smaller share needs at least as many steps
        split = axis_split(x0, margin * swing_rad, omega)
        if split is None:
            return None
        planned = _plan(lin, x0, split, len(gains), limit, omega, model.tau, max(least - 1, 0),
                        knot_steps)
        if planned is None:
            return None
        least, reference = planned
        flown = flown_peak(reference, model, gains, x0)
        if flown <= swing_rad:
            return reference
        # The flown swing grows about in proportion to the planned one: first the same
        # length for a share that small (its slack steps leave room), one whole program
        # instead of a search, and a shorter flight than the least of that share plus slack.
        split = axis_split(x0, margin * swing_rad * RESHARE_AIM * swing_rad / flown, omega)
        if split is not None:
            solutions = _solve_all(_axes(lin, x0, split, limit, omega, knot_steps),
                                   reference.steps)
            if solutions is not None:
                reshared = _reference(solutions, reference.steps, omega, split)
                if flown_peak(reshared, model, gains, x0) <= swing_rad:
                    return reshared
        margin *= min(FIRST_MARGIN * swing_rad / flown, 0.98)
    return None


def tracking_action(reference: MinTimeReference, gains: np.ndarray, j: int, state
                    ) -> np.ndarray:
    """The action [m/s^2] (3,) at the reference's step ``j`` from ``state`` (10,): its own,
    corrected by the LQR of the same time to go (the last ``n`` of ``gains``), unclipped."""
    k = len(gains) - reference.steps + j
    return reference.actions[j] - gains[k] @ (np.asarray(state, float) - reference.states[j])


def flown_peak(reference: MinTimeReference, model: Dynamics, gains: np.ndarray, state,
               limit: float = ACTION_LIMIT_M_S2) -> float:
    """The largest swing amplitude [rad] when ``model`` flies ``reference`` from ``state``,
    tracked by ``gains``, with the actions clipped to ``limit`` [m/s^2]."""
    x = np.asarray(state, float)
    if compiled_kind(model) is not None:  # the planning models: one compiled loop
        return fly_tracked(model, x, reference.actions, reference.states, gains,
                           len(gains) - reference.steps, 0, reference.steps, limit)[2]
    load = model.load
    omega2 = load.gravity / load.cable_length
    peak = 0.0
    for j in range(reference.steps):
        a = np.clip(tracking_action(reference, gains, j, x), -limit, limit)
        x = model.step(x, a)
        peak = max(peak, swing_amplitude_sq_one(x[6:10], omega2))
    return math.sqrt(peak)
