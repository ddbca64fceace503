"""Flying greedy plans: from each start until arrival or the longest duration, on an
executing simulator (paper, noisy or pendulum) that steps the true state while the planner
chooses each action with its planning model (:class:`.greedy.GreedyPlanner`). A planner
with a settle flies one start at a time; without, a batch steps together. With the
planning model as simulator the two coincide, and a settle or minimum-time reference is
flown in one compiled loop (:mod:`.tracked_flight`).

States relative to the goal (:mod:`..dynamics.state`); metres, seconds, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import MAX_DURATION_S, TAU_S
from ..dynamics.models import affine_next
from ..dynamics.protocol import Dynamics
from ..dynamics.state import STATE_DIM, swing_deg
from ..errors import ConfigError
from .arrival import ArrivalRule
from .greedy import GreedyPlanner

__all__ = ['Rollout', 'rollout']


@dataclass
class Rollout:
    """Trajectories of a batch, time-major, padded after each one's end.

    Attributes
    ----------
    states : (T + 1, N, 10) states relative to the goal; rows after ``steps[n]`` repeat the
        final state
    actions : (T, N, 3) accelerations [m/s^2]; zero after the end
    steps : (N,) number of steps each trajectory took
    reached : (N,) whether each arrived (by the arrival rule) within the duration
    tau : step [s]
    references : the minimum-time reference each trajectory started with (or None), where
        the planner has the minimum-time approach; else empty
    """

    states: np.ndarray
    actions: np.ndarray
    steps: np.ndarray
    reached: np.ndarray
    tau: float = TAU_S
    references: tuple = ()

    @property
    def arrival_time(self) -> np.ndarray:
        """(N,) time of arrival [s]; NaN where the goal was not reached."""
        return np.where(self.reached, self.steps * self.tau, np.nan)

    def max_swing_deg(self) -> np.ndarray:
        """(N,) largest swing |eta| [deg] of each trajectory up to its end."""
        sw = swing_deg(self.states)
        t = np.arange(len(sw))[:, None]
        return np.max(np.where(t <= self.steps[None, :], sw, 0.0), axis=0)

    def final_states(self) -> np.ndarray:
        return self.states[self.steps, np.arange(len(self.steps))]

    def trajectory(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """States (steps + 1, 10) and actions (steps, 3) of trajectory ``n``, unpadded."""
        k = int(self.steps[n])
        return self.states[:k + 1, n], self.actions[:k, n]


def rollout(planner: GreedyPlanner, simulator: Dynamics, starts: np.ndarray,
            max_duration: float = MAX_DURATION_S, arrival: ArrivalRule = ArrivalRule()
            ) -> Rollout:
    """Fly the greedy policy from each start (N, 10) until arrival or ``max_duration`` [s].

    A trajectory that starts inside the arrival rule has zero steps.
    """
    starts = np.atleast_2d(np.asarray(starts, float))
    single = planner.method == 'exact' and not planner.batched and \
        hasattr(planner.model, 'affine_one')
    if single and (len(starts) == 1 or planner.settle is not None):
        # The settle keeps per-trajectory state (its clock): one start at a time.
        return _stack([_rollout_one(planner, simulator, s, max_duration, arrival)
                       for s in starts])
    if planner.settle is not None:
        raise ConfigError('the terminal settle plans one trajectory at a time: it needs the '
                          "'exact' method, one value function and an affine planning model")
    n = len(starts)
    tau = simulator.tau
    max_steps = int(round(max_duration / tau))
    states = np.empty((max_steps + 1, n, STATE_DIM))
    actions = np.zeros((max_steps, n, 3))
    states[0] = starts
    active = ~arrival.arrived(starts)
    steps = np.zeros(n, dtype=np.int64)
    current = starts.copy()
    for k in range(max_steps):
        if not active.any():
            states[k + 1:] = current
            break
        idx = np.flatnonzero(active)
        a = planner.actions(current[idx], rows=idx)
        current[idx] = simulator.step(current[idx], a)
        actions[k, idx] = a
        steps[idx] += 1
        states[k + 1] = current
        active[idx] = ~arrival.arrived(current[idx])
    reached = arrival.arrived(current)
    return Rollout(states=states, actions=actions, steps=steps, reached=reached, tau=tau)


def _rollout_one(planner: GreedyPlanner, simulator: Dynamics, start: np.ndarray,
                 max_duration: float, arrival: ArrivalRule) -> Rollout:
    """:func:`rollout` for one start, by the one-state solvers (same actions, far less overhead).

    When the simulator is the planning model itself, the next state is the ``c + B a`` the
    planner has already computed; any other simulator is stepped as usual.
    """
    tau = simulator.tau
    max_steps = int(round(max_duration / tau))
    same_model = type(simulator) is type(planner.model) and \
        simulator.load == planner.model.load and simulator.tau == planner.model.tau
    state = [float(x) for x in start]
    states: list[list[float]] = [state]
    actions: list[list[float]] = []
    reached = arrival.arrived_one(state)
    settles = planner.settle_run()
    while not reached and len(actions) < max_steps:
        k = None if settles is None else settles.step(state, len(actions))
        if settles is not None and k is not None:
            flown = settles.fly(state, k, planner.model, max_steps - len(actions)) \
                if same_model else None
            if flown is not None:  # on to the settle's last step or to a knock, compiled
                states += flown[0].tolist()
                actions += flown[1].tolist()
                state = states[-1]
                continue
            action = settles.action(k, state)
            if same_model:
                c, B = planner.model.affine_one(state)  # type: ignore[attr-defined]
            may_arrive = k == settles.last_step  # a settle counts arrival at its end
        else:
            idx, c, B = planner._choose_one(state)
            action, may_arrive = planner.grid.values(idx), True
        if same_model:
            state = affine_next(c, B, action).tolist()
        else:
            state = simulator.step(np.array(state), action).tolist()
        reached = may_arrive and arrival.arrived_one(state)
        states.append(state)
        actions.append(action.tolist())
    k = len(actions)
    all_states = np.empty((max_steps + 1, 1, STATE_DIM))
    all_states[:k + 1, 0] = states
    all_states[k + 1:, 0] = states[-1]
    all_actions = np.zeros((max_steps, 1, 3))
    all_actions[:k, 0] = np.reshape(actions, (k, 3))
    return Rollout(states=all_states, actions=all_actions, steps=np.array([k]),
                   reached=np.array([reached]), tau=tau,
                   references=() if settles is None else (settles.started_reference,))


def _stack(rollouts: list[Rollout]) -> Rollout:
    """One :class:`Rollout` of the single-trajectory rollouts side by side."""
    if len(rollouts) == 1:
        return rollouts[0]
    return Rollout(states=np.concatenate([r.states for r in rollouts], axis=1),
                   actions=np.concatenate([r.actions for r in rollouts], axis=1),
                   steps=np.concatenate([r.steps for r in rollouts]),
                   reached=np.concatenate([r.reached for r in rollouts]),
                   tau=rollouts[0].tau,
                   references=sum((r.references for r in rollouts), ()))
