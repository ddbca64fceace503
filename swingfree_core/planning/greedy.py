"""Greedy trajectory generation: ``a = argmax_{a in A} psi . F(P(s, a))`` at 50 Hz.

The planner chooses each action with its *planning model* (the paper model, affine in the
action); a plan is flown on an executing simulator by :func:`.rollout.rollout`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..defaults import (
    ACTION_LIMIT_M_S2,
    ACTION_STEP_M_S2,
)
from ..dynamics.models import PaperModel
from ..dynamics.protocol import Dynamics
from ..errors import ConfigError
from . import min_time_axis, tracked_flight
from .actions import ActionGrid
from .aim import GoalAim
from .argmax import brute_force_argmax, exact_grid_argmax
from .argmax_scalar import exact_grid_argmax_one, quadratic_from_affine, terms_array
from .arrival import swing_amplitude_sq
from .coupled_value import CoupledValue
from .governor import ReferenceGovernor
from .min_time import MinTimeReference
from .settle import SettleResponse, TerminalSettle, check_settle
from .settle_run import SettleRun
from .swing_budget import (
    brute_force_budget_argmax,
    budget_quadratic,
    constrained_argmax_one,
    effective_budget2,
    next_swing2,
)
from .value import PsiBatch, ValueFunction

__all__ = ['GreedyPlanner', 'FINE_GRID']

FINE_GRID = ActionGrid((-ACTION_LIMIT_M_S2,) * 3, (ACTION_LIMIT_M_S2,) * 3, ACTION_STEP_M_S2)


class GreedyPlanner:
    """Chooses greedy actions for a batch of states.

    Parameters
    ----------
    value : the learned value function (psi < 0), or a :class:`PsiBatch` with one psi per
        trajectory of the batch
    grid : action set, default the fine (-3:0.05:3)^3
    model : planning model, must be affine in the action for ``method='exact'``
    method : ``exact`` (fast exact grid argmax) or ``brute`` (full enumeration)
    max_swing_deg : swing budget [deg]: every action keeps the predicted swing of the next
        state within it while some action can (:mod:`.swing_budget`); 0: none
    goal_horizon_m : aim at most this far [m] along the line to the goal; 0: at the goal (with
        a budget the budget's reference governor and braking horizon also hold the aim
        closer, :mod:`.aim`, :mod:`.governor`)
    settle_s : near the goal, a finite-horizon LQR of this duration [s] flies the last
        stretch to rest (:mod:`.settle`; in :func:`rollout` and the closed loop); 0: none
    min_time_s : where the goal can be reached at rest from the start within this long [s]
        under the swing budget, fly the minimum-time reference, tracked by the settle's LQR
        (:mod:`.min_time`); needs ``settle_s``; 0: none
    """

    def __init__(self, value: ValueFunction | CoupledValue | PsiBatch,
                 grid: ActionGrid = FINE_GRID, model: Dynamics | None = None,
                 method: str = 'exact', max_swing_deg: float = 0.0,
                 goal_horizon_m: float = 0.0, settle_s: float = 0.0,
                 min_time_s: float = 0.0) -> None:
        if method not in ('exact', 'brute'):
            raise ConfigError(f"method must be 'exact' or 'brute', got {method!r}")
        if not (math.isfinite(max_swing_deg) and max_swing_deg >= 0.0):
            raise ConfigError(f'max_swing_deg must be a number >= 0 (0: no budget), got '
                              f'{max_swing_deg!r}')
        if not (math.isfinite(goal_horizon_m) and goal_horizon_m >= 0.0):
            raise ConfigError(f'goal_horizon_m must be a number >= 0 (0: none), got '
                              f'{goal_horizon_m!r}')
        check_settle(settle_s, min_time_s)
        self.goal_horizon_m = float(goal_horizon_m)
        self.value = value
        self.grid = grid
        self.model: Dynamics = model if model is not None else PaperModel()
        self.method = method
        self.max_swing_deg = float(max_swing_deg)
        self._budget2 = math.radians(max_swing_deg) ** 2 if max_swing_deg > 0 else None
        if self._budget2 is not None and not hasattr(self.model, 'affine_one'):
            raise ConfigError('a swing budget needs a planning model affine in the action')
        load = getattr(self.model, 'load', None)
        # omega^2 = g / L of the planning model's pendulum [1/s^2] (the budget's amplitude).
        self._omega2: float = load.gravity / load.cable_length if load is not None else 1.0
        terms = None if isinstance(value, PsiBatch) else value.weight_terms
        self._terms = None if terms is None else terms_array(terms)
        #: Where plans aim: the goal, or a point on the way (goal horizon, budget governor);
        #: with a :class:`PsiBatch`, each psi has its own (:meth:`_aim_of`).
        self.aim = self._aim_of(terms)
        self._aims: dict[tuple, GoalAim] = {}
        self._lower_array = np.array(grid.lower, float)
        self._counts = np.array(grid.counts, np.int64)
        #: Steps planned so far on which no action could keep the budget (the fallback ran).
        self.budget_exceeded_steps = 0
        self._hint: tuple[int, int, int] | None = None
        #: The terminal settle, or None (``settle_s`` 0).
        self.settle = TerminalSettle(float(settle_s), min_time_s=float(min_time_s)) \
            if settle_s > 0.0 else None
        self._settle_response: SettleResponse | None = None
        self._warm: tuple | None = None

    def _aim_of(self, terms) -> GoalAim:
        """The aim of a planner whose value has these weight terms (None: no governor)."""
        governor = None
        if self._budget2 is not None and terms is not None and \
                getattr(self.model, 'is_affine', False):
            governor = ReferenceGovernor(terms, self.model, self.max_swing_deg)
        return GoalAim.of(self.goal_horizon_m, self.max_swing_deg, governor)

    def _row_aim(self, psi: np.ndarray) -> GoalAim:
        """The aim for one psi of a :class:`PsiBatch`, built once."""
        key = tuple(psi.tolist())
        if key not in self._aims:
            self._aims[key] = self._aim_of(ValueFunction(psi).weight_terms)
        return self._aims[key]

    @property
    def batched(self) -> bool:
        """True when the value holds one psi per trajectory (:class:`PsiBatch`)."""
        return isinstance(self.value, PsiBatch)

    def actions(self, states: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Greedy accelerations [m/s^2], shape (N, 3), for states (N, 10); with a
        :class:`PsiBatch`, ``rows`` says which psi each state uses."""
        states = np.atleast_2d(states)
        value = self.value
        aims = None
        if isinstance(value, PsiBatch):
            value = value.take(np.arange(len(states)) if rows is None else rows)
            if self._budget2 is not None:
                aims = [self._row_aim(psi) for psi in value.psi]
        elif self.method == 'exact' and len(states) == 1 and hasattr(self.model, 'affine_one'):
            return self.grid.values(np.array([self.action_index_one(states[0])]))
        if aims is None:
            aimed = self.aimed_states(states)
        else:
            aimed = np.concatenate([aim.aimed(s[None]) for aim, s in zip(aims, states)])
        solve = exact_grid_argmax if self.method == 'exact' else brute_force_argmax
        idx = solve(value, self.grid, self.model, aimed)
        if self._budget2 is not None:
            idx = self._within_budget(value, states, aimed, idx, aims)
        return self.grid.values(idx)

    def _within_budget(self, value, states: np.ndarray, aimed: np.ndarray,
                       idx: np.ndarray, aims: list[GoalAim] | None) -> np.ndarray:
        """Replace the rows whose action breaks the budget by the constrained solution
        (``aimed``: the states as the planner aims from them, :meth:`aimed_states`;
        ``aims``: each row's aim, None: the planner's)."""
        amp2 = swing_amplitude_sq(self.model.step(aimed, self.grid.values(idx)), self._omega2)
        for n in np.flatnonzero(amp2 > self._budget2):
            one = ValueFunction(value.psi[n]) if isinstance(value, PsiBatch) else value
            if self.method == 'brute':
                idx[n] = brute_force_budget_argmax(one, self.grid, self.model, aimed[n],
                                                   math.radians(self.max_swing_deg))[0]
            else:  # it aims from the state itself
                aim = self.aim if aims is None else aims[n]
                idx[n] = self._solve_one(states[n], terms_array(one.weight_terms), aim)[0]
        return idx

    def warm_up(self) -> float:
        """Compile the per-step solvers (numba; cached on disk after the first time, about
        20 s) by choosing one budgeted action from a swinging state, on a fresh planner of the
        same value, grid and model, and build the settles' tables and compile their flight
        (and the minimum-time approach's programs, laid out for every length within its
        reach): a node calls this before it serves its first plan. Returns the seconds."""
        started = time.monotonic()
        value = ValueFunction(self.value.psi[0]) if isinstance(self.value, PsiBatch) \
            else self.value
        model = self.model if hasattr(self.model, 'affine_one') else PaperModel()
        state = [-2.0, -2.0, 1.0, 1.0, 1.0, 0.0, 0.2, -0.2, 0.5, 0.5]
        GreedyPlanner(value, self.grid, model, max_swing_deg=1.0).action_index_one(state)
        if self.settle is not None:
            self.settle_run()  # the settles' LQR tables (the minimum-time one: 1.3 s at 12 s)
            tracked_flight.warm_up()  # a plan flies its settles compiled
            if self.settle.min_time_s > 0.0:
                min_time_axis.warm_up(round(self.settle.min_time_s / self.model.tau))
        return time.monotonic() - started

    def action_index_one(self, state) -> tuple[int, int, int]:
        """Grid index of the greedy action for one state, by the compiled exact solver."""
        return self._choose_one(state)[0]

    def _choose_one(self, state):
        """(grid index, c, B) for one state, ``c + B a`` being the planning model's next state."""
        return self._solve_one(state, self._terms, self.aim)

    def _solve_one(self, state, terms, aim: GoalAim):
        if not math.isfinite(sum(state)):  # the compiled solvers would not notice
            raise ValueError(f'cannot plan from a state that is not finite: {list(state)}')
        shift = aim.shift_one(state)
        if shift is not None:
            state = [state[0] + shift[0], state[1] + shift[1], state[2] + shift[2]] + \
                [float(x) for x in state[3:]]
        c, B = self.model.affine_one(state)  # type: ignore[attr-defined]
        lower, step = self._lower_array, self.grid.step
        Qu, u = quadratic_from_affine(c, B, terms, lower, step)
        idx = exact_grid_argmax_one(Qu, u, self._counts)
        if self._budget2 is not None:
            # Beyond the budget (a start, a knock, model error) the swing may not grow: the
            # value, which damps it, chooses among the actions that keep it from growing.
            budget2 = effective_budget2(state, self._budget2, self._omega2)
            feasible = True
            if next_swing2(c, B, lower, step, idx[0], idx[1], idx[2], self._omega2) > budget2:
                K, k, k0 = budget_quadratic(c, B, lower, step, self._omega2)
                idx, feasible, self._warm = constrained_argmax_one(
                    Qu, u, self._counts, K, k, k0, budget2, self._hint, self._warm, idx)
            if not feasible or budget2 > self._budget2:
                self.budget_exceeded_steps += 1
            self._hint = idx
        if shift is not None:  # c is the next state of the true position again
            c[0], c[1], c[2] = c[0] - shift[0], c[1] - shift[1], c[2] - shift[2]
        return idx, c, B

    def settle_response(self) -> SettleResponse:
        """The longest settle's LQR and its response on the planning model, computed once
        (every settle is its last steps, :class:`.settle.TerminalSettle`)."""
        if self.settle is None:
            raise ConfigError('this planner has no settle (settle_s is 0)')
        if self._settle_response is None:
            self._settle_response = self.settle.response(self.model)  # type: ignore[arg-type]
        return self._settle_response

    def settle_start(self, state) -> int | None:
        """The step of :meth:`settle_response` a settle from this state (relative to the
        goal) starts at, or None where the settle does not take over."""
        if self.settle is None:
            return None
        return self.settle.start_one(state, self.settle_response(), self.max_swing_deg)

    def near_goal(self, state) -> bool:
        """Whether the settle takes over at this state (relative to the goal)."""
        return self.settle_start(state) is not None

    def settle_run(self, reference: MinTimeReference | None = None, solve: bool = True
                   ) -> SettleRun | None:
        """A new flight's settles (:class:`.settle_run.SettleRun`: ``reference``, a
        minimum-time reference to start with; ``solve``, whether its first step may plan
        one), or None without a settle."""
        if self.settle is None:
            return None
        return SettleRun(self.settle, self.settle_response(), self.max_swing_deg, self.model,
                         reference, solve)

    def aimed_states(self, states: np.ndarray) -> np.ndarray:
        """States (N, 10) with the goal moved to where the planner aims (:mod:`.aim`)."""
        return self.aim.aimed(states)
