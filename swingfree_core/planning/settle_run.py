"""The settles of one flight: when the LQR settle or the minimum-time approach flies, and
when the greedy law does. Plans (:func:`.rollout.rollout`) and the closed loop
(:mod:`..flight.closed_loop`) share it.
"""

from __future__ import annotations

import math

import numpy as np

from ..defaults import ACTION_LIMIT_M_S2
from ..dynamics.protocol import Dynamics
from .arrival import swing_amplitude_sq_one
from .min_time import Linearization, MinTimeReference, min_time_reference, tracking_action
from .settle import (
    ACTION_SHARE,
    RESTART_SWING_SHARE,
    SettleResponse,
    TerminalSettle,
    settle_action,
)
from .tracked_flight import compiled_kind, fly_tracked, knocked

__all__ = ['SettleRun', 'forget_planned', 'MAX_KNOCKS']

#: The references planned lately, by start, cap and planning model: plans from one start
#: (a batch of trials, a node asked twice) solve the cone programs once.
_PLANNED: dict[tuple, MinTimeReference | None] = {}
_PLANNED_MAX = 256
#: After this many settles (a minimum-time reference counts as one) ended by a knock, the
#: greedy law flies the rest of the flight. On a plant whose attitude loop lags (the MuJoCo
#: quadrotor) settles started again and again were each ended by the lag: one knocked flight
#: started ten and arrived at 23.4 s; with this rule at 6.5 s (``docs/method.md``).
MAX_KNOCKS = 2


def forget_planned() -> None:
    """Empty the cache of recent references, so the next plans solve theirs anew (for
    measuring what a plan costs)."""
    _PLANNED.clear()


class SettleRun:
    """The settles of one flight, one step at a time: which step of which settle to fly
    now, or none (the greedy law).

    A settle starts where the state is near (:meth:`TerminalSettle.start_one`) and runs on
    its own clock. With a minimum-time approach (``TerminalSettle.min_time_s``), the first
    step tries a minimum-time reference (:mod:`.min_time`) from the start; where one exists
    the whole flight follows it, tracked by the settle's LQR.

    Only the start tries it. Tried again on the way (every half second) it took the
    noise-free plan from (-20,-20,15) under 15 deg from 8.58 s to 7.60 s, but under the
    noisy model's 5% state noise the references were knocked off, and 98 of 100 trials
    arrived instead of 99 (``docs/method.md``). A start-only try also keeps every later
    tick of the closed loop free of the solver.

    A knock that puts the rest of a settle beyond the swing cap by more than
    :data:`.settle.KNOCK_SLACK_DEG` (:func:`.tracked_flight.knocked`: what it tracks, rest at
    the goal or a reference, plus the LQR's predicted answer to the deviation from it) ends
    it: the greedy law again, and a
    new settle as soon as one hands over once the greedy law has damped the swing to
    :data:`RESTART_SWING_SHARE` of the cap, but after :data:`MAX_KNOCKS` knocked ones none:
    the greedy law flies the rest. A settle that has run to its end without meeting
    the arrival rule (another model, noise) leaves the rest to the greedy law at the goal:
    no new settle starts until the state has left the near region. Starting one at once
    cost a whole shortest settle (1.2 s) for what was left: the finite-horizon LQR's first
    steps are large even for a small state (its swing weights), so the shortest settles are
    often beyond the action limits there, and the next longer one was taken.

    Parameters
    ----------
    settle : when settles hand over
    response : the LQR settle's response on the planning model
    max_swing_deg : the swing budget [deg], 0: none (the settle's own cap then)
    model : the planning model; needed for the minimum-time approach
    reference : the minimum-time reference to fly from the first step, already planned (the
        closed loop flies its plan's); None: plan one there, if ``solve``
    solve : whether the first step may plan a reference (cone programs, tens to hundreds of
        milliseconds: the closed loop's ticks never do)
    """

    def __init__(self, settle: TerminalSettle, response: SettleResponse,
                 max_swing_deg: float = 0.0, model: Dynamics | None = None,
                 reference: MinTimeReference | None = None, solve: bool = True) -> None:
        self.settle, self.response, self.max_swing_deg = settle, response, max_swing_deg
        self._began: float | None = None  # when the settle under way began [steps]
        self._first = 0  # and its first step of its response
        self._ended = False  # a settle has run to its end and the state has stayed near
        self._knocked = False  # a knock ended the last settle, and none has started since
        self._knocks = 0  # the settles and references a knock has ended in this flight
        self._active = response  # the response of the settle under way
        #: The minimum-time reference under way, or None (an LQR settle, or none).
        self.reference: MinTimeReference | None = None
        self._min_time = None
        if settle.min_time_s > 0.0:
            if model is None:
                raise ValueError('the minimum-time approach needs the planning model')
            self._min_time = (model, settle.min_time_response(model))  # type: ignore[arg-type]
        self._min_time_due = self._min_time is not None  # the first step tries it
        self._given, self._solve = reference, solve
        #: The reference the flight started with, or None.
        self.started_reference: MinTimeReference | None = None
        self._rest: tuple | None = None  # what an LQR settle tracks: rest (:meth:`_tracked`)

    @property
    def last_step(self) -> int:
        """The last step of the settle under way's response: the settle ends with it."""
        return len(self._active.gains) - 1

    def step(self, state, now_steps: float) -> int | None:
        """The settle step to fly at ``now_steps`` (time in steps of the planning model,
        from any origin) from ``state`` (10,), or None where the greedy law applies."""
        if self._began is not None:
            k = self._first + int(round(now_steps - self._began))
            if k > self.last_step:
                self._began, self._ended, self.reference = None, True, None
            elif k > self._first and not self._continues(state, k):
                self._began, self._knocked, self.reference = None, True, None
                self._knocks += 1
            else:
                return k
        if self._ended:
            if self.settle.within_region(state):
                return None
            self._ended = False
        if self._knocked and (self._knocks >= MAX_KNOCKS or not self._damped(state)):
            return None
        start = self._start_min_time(state)
        if start is None:
            self._active = self.response
            start = self.settle.start_one(state, self.response, self.max_swing_deg)
        if start is not None:
            self._began, self._first, self._knocked = float(now_steps), start, False
        return start

    def action(self, k: int, state) -> np.ndarray:
        """The acceleration [m/s^2] (3,) at step ``k`` of the settle under way, from
        ``state`` (10,), clipped to the action limits."""
        if self.reference is None:
            return settle_action(self._active.gains, k, state)
        return np.clip(tracking_action(self.reference, self._active.gains, k - self._first,
                                       state), -ACTION_LIMIT_M_S2, ACTION_LIMIT_M_S2)

    def fly(self, state, k: int, model: Dynamics, steps: int
            ) -> tuple[np.ndarray, np.ndarray] | None:
        """Fly the settle under way (or reference) on ``model`` from ``state`` (10,) at its
        step ``k``, the one :meth:`step` has just given, in one compiled loop
        (:mod:`.tracked_flight`): at most ``steps`` steps, and no further than the step
        before its last (where a plan checks arrival) or the first a knock would end. The
        states after each step flown (m >= 1, 10) and their actions (m, 3), as stepping
        :meth:`step` and :meth:`action` would fly them; None where ``model`` has no compiled
        step or only the last step is left (step in Python then)."""
        if compiled_kind(model) is None or k >= self.last_step or steps <= 0:
            return None
        j0 = k - self._first
        actions, states, swings, peaks = self._tracked()
        knock = (swings, peaks, self._active, self._cap_rad())
        flown, flown_actions, _ = fly_tracked(
            model, state, actions, states, self._active.gains, self._first, j0,
            min(len(actions) - 1, j0 + steps), ACTION_LIMIT_M_S2, knock)
        return flown, flown_actions

    def _tracked(self) -> tuple:
        """What the settle under way tracks, one row a step of it: actions (m, 3), states
        (m + 1, 10), their swings (m + 1, 4) and largest swing after each step (m + 1,); a
        reference's own, or for an LQR settle rest at the goal (zeros, made once per length)."""
        if self.reference is not None:
            ref = self.reference
            return ref.actions, ref.states, ref.swings, ref.tail_peaks
        length = self.last_step - self._first + 1
        if self._rest is None or len(self._rest[0]) != length:
            self._rest = (np.zeros((length, 3)), np.zeros((length + 1, 10)),
                          np.zeros((length + 1, 4)), np.zeros(length + 1))
        return self._rest

    def _start_min_time(self, state) -> int | None:
        """At the flight's first step, start a minimum-time reference where one exists:
        its first step of its response, or None."""
        if self._min_time is None or not self._min_time_due:
            return None
        self._min_time_due = False
        model, response = self._min_time
        reference = self._given
        if reference is None and self._solve:
            cap = self._cap_rad()
            key = (tuple(float(x) for x in state), cap, getattr(model, 'name', ''),
                   getattr(model, 'load', None), model.tau, len(response.gains))
            if key not in _PLANNED:
                if len(_PLANNED) >= _PLANNED_MAX:
                    del _PLANNED[next(iter(_PLANNED))]
                # The linearization (about 1 ms) only where the cone programs are solved:
                # a closed-loop flight's policy is built in a tick and never solves.
                _PLANNED[key] = min_time_reference(
                    np.asarray(state, float), cap, model, Linearization.of(model),
                    response.gains, ACTION_SHARE * ACTION_LIMIT_M_S2)
            reference = _PLANNED[key]
        if reference is None or reference.steps > len(response.gains):
            return None
        self.reference = self.started_reference = reference
        self._active = response
        return len(response.gains) - reference.steps

    def _continues(self, state, k: int) -> bool:
        """Whether no knock ends the settle under way at its step ``k`` from ``state``.

        The compiled flight's own check (a bound first, the prediction where it does not
        decide), so a tick and a plan end a settle or a reference at the same step. Only
        the swing is checked, not the actions: near a settle's end its gains are large, so
        a small tracking error (the MuJoCo plant's cascade) predicts large actions, and
        ending the settle on that made it restart over and over (5 deg of residual swing).
        """
        _, states, swings, peaks = self._tracked()
        return not knocked(state, k - self._first, k, states, swings, peaks, self._active,
                           self._cap_rad())

    def _cap_rad(self) -> float:
        """The swing cap [rad]: the budget, or the settle's own swing where there is none."""
        return math.radians(self.settle.swing_cap_deg(self.max_swing_deg))

    def _damped(self, state) -> bool:
        """Whether the swing amplitude of ``state`` is within :data:`RESTART_SWING_SHARE` of
        the swing cap."""
        return swing_amplitude_sq_one(state[6:10], self.response.omega2) <= (
            RESTART_SWING_SHARE * self._cap_rad()) ** 2
