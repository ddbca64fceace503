"""The paper's experiments (Section IV): Table II, the baselines of Fig. 6, the trajectories of
Fig. 5 and a multi-waypoint mission, each as data a test or a report can check.

Residual swing, what makes a trajectory swing-free: after arrival (or, for a baseline, after
its last step) the vehicle holds its position for ``HOLD_S`` seconds under a stiff PD hold,
``a = -12 p - 7 v`` (clipped to 3 m/s^2, the simulated autopilot's gains), and the largest
swing in that window is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import HOLD_S, MAX_DURATION_S
from ..dynamics.models import SIMULATOR_NAMES, PaperModel, make_model
from ..dynamics.protocol import Dynamics
from ..dynamics.state import LoadParams, P, V, make_state, swing_deg
from ..errors import ConfigError
from ..planning.arrival import ArrivalRule
from ..planning.greedy import FINE_GRID, GreedyPlanner
from ..planning.rollout import rollout
from ..planning.summary import TrajectorySummary
from ..planning.value import PsiBatch, ValueFunction
from .baselines import ACCEL_LIMIT, cubic, dp_lqr, execute, shaped, zv_shaper, zvd_shaper

__all__ = ['START_SETS', 'SIMULATORS', 'ALL_SIMULATORS', 'make_simulator', 'HOLD_S', 'hold',
           'table2', 'summarize',
           'compare_baselines', 'trajectories', 'mission']

START_SETS = ('(-2,-2,1)', '(-20,-20,15)', '[4,5]^3', '[-1,1]^3')
SIMULATORS = SIMULATOR_NAMES  # the paper's (the defaults of every experiment)
ALL_SIMULATORS = SIMULATORS + ('mujoco',)  # and the physics plant


def make_simulator(name: str, load: LoadParams = LoadParams(), seed: int | None = 0
                   ) -> Dynamics:
    """A simulator by name: the models of :func:`make_model`, or ``mujoco`` (the MuJoCo
    quadrotor flown through the 50 Hz setpoint interface, :mod:`..plants.mujoco_model`)."""
    if name == 'mujoco':
        from ..plants.mujoco_model import MujocoModel
        return MujocoModel(load)
    return make_model(name, load, seed)
HOLD_KP, HOLD_KD = 12.0, 7.0


def start_states(start_set: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 10) start states of a start set, at rest; random sets draw one per trial."""
    if start_set == '(-2,-2,1)':
        positions = np.tile([-2.0, -2.0, 1.0], (n, 1))
    elif start_set == '(-20,-20,15)':
        positions = np.tile([-20.0, -20.0, 15.0], (n, 1))
    elif start_set == '[4,5]^3':
        positions = rng.uniform(4.0, 5.0, (n, 3))
    elif start_set == '[-1,1]^3':
        positions = rng.uniform(-1.0, 1.0, (n, 3))
    else:
        raise ConfigError(f'unknown start set {start_set!r}; choose from {START_SETS}')
    return np.array([make_state(p) for p in positions])


def hold(simulator: Dynamics, states: np.ndarray, seconds: float = HOLD_S) -> np.ndarray:
    """States (k + 1, N, 10) while the vehicles (N, 10) hold their positions."""
    out = [np.atleast_2d(states)]
    for _ in range(int(round(seconds / simulator.tau))):
        s = out[-1]
        a = np.clip(-HOLD_KP * s[:, P] - HOLD_KD * s[:, V], -ACCEL_LIMIT, ACCEL_LIMIT)
        out.append(simulator.step(s, a))
    return np.array(out)


def _mean_std(values: np.ndarray) -> dict:
    values = np.asarray(values, float)
    if values.size == 0:
        return {'mean': None, 'std': None}
    return {'mean': float(np.mean(values)), 'std': float(np.std(values))}


def summarize(reached, arrival_time, final_distance, final_swing, max_swing,
              residual_swing) -> dict:
    """Row statistics: reached percentage, then mean/std over the trajectories that arrived."""
    reached = np.asarray(reached, bool)
    pick = {k: np.asarray(v, float)[reached] for k, v in dict(
        arrival_time_s=arrival_time, final_distance_m=final_distance,
        final_swing_deg=final_swing, max_swing_deg=max_swing,
        residual_swing_deg=residual_swing).items()}
    row: dict = {'trials': int(reached.size), 'reached_pct': float(100.0 * reached.mean())}
    row.update({k: _mean_std(v) for k, v in pick.items()})
    return row


def table2(psi_trials: np.ndarray, seed: int = 0, load: LoadParams = LoadParams(),
           start_sets=START_SETS, simulators=SIMULATORS, progress=None) -> list[dict]:
    """Rows of Table II: one per start set and simulator, each trial with its own psi."""
    psi_trials = np.asarray(psi_trials, float)
    n = len(psi_trials)
    planner = GreedyPlanner(PsiBatch(psi_trials), FINE_GRID, PaperModel(load))
    arrival = ArrivalRule.for_load(load)
    rows = []
    for i, start_set in enumerate(start_sets):
        starts = start_states(start_set, n, np.random.default_rng([seed, i]))
        for j, sim_name in enumerate(simulators):
            sim = make_simulator(sim_name, load, seed=seed * 1000 + 10 * i + j)
            result = rollout(planner, sim, starts, MAX_DURATION_S, arrival)
            final = result.final_states()
            held = hold(sim, final)
            row = {'start_set': start_set, 'simulator': sim_name}
            row.update(summarize(
                result.reached, result.arrival_time, np.linalg.norm(final[:, P], axis=1),
                swing_deg(final), result.max_swing_deg(),
                np.max(swing_deg(held), axis=0)))
            rows.append(row)
            if progress is not None:
                progress(1)
    return rows


@dataclass
class MethodRun:
    """One method's trajectory and its hold: states (n+1, 10), actions (n, 3), hold states."""

    name: str
    states: np.ndarray
    actions: np.ndarray
    held: np.ndarray
    reached: bool

    def summary(self, tau: float) -> TrajectorySummary:
        return TrajectorySummary.of_states(self.states, tau, self.reached, self.held)

    def metrics(self, tau: float) -> dict:
        return {'method': self.name, **self.summary(tau).as_dict(
            'reached', 'duration_s', 'final_distance_m', 'final_swing_deg', 'max_swing_deg',
            'residual_swing_deg', 'max_speed_m_s', digits={'duration_s': 3})}


def compare_baselines(psi, start: np.ndarray, simulator_name: str = 'paper',
                      load: LoadParams = LoadParams(), seed: int = 0) -> list[MethodRun]:
    """The learned trajectory from ``start`` and cubic, DP, ZV and ZVD of the same duration."""
    sim = make_simulator(simulator_name, load, seed)
    arrival = ArrivalRule.for_load(load)
    planner = GreedyPlanner(ValueFunction(psi), FINE_GRID, PaperModel(load))
    result = rollout(planner, sim, start[None], MAX_DURATION_S, arrival)
    states, actions = result.trajectory(0)
    duration = len(actions) * sim.tau
    runs = [MethodRun('AVI (learned)', states, actions, hold(sim, states[-1])[:, 0],
                      bool(result.reached[0]))]
    controllers = [cubic(start, duration), dp_lqr(duration, PaperModel(load))]
    for name, shaper in (('ZV', zv_shaper(load)), ('ZVD', zvd_shaper(load))):
        controllers.append(shaped(start, duration, shaper, name=name))
    for controller in controllers:
        s, a = execute(controller, sim, start)
        runs.append(MethodRun(getattr(controller, 'name', 'baseline'), s, a,
                              hold(sim, s[-1])[:, 0], bool(arrival.arrived(s[-1]))))
    return runs


def trajectories(psi_trials: np.ndarray, start=(-2.0, -2.0, 1.0),
                 load: LoadParams = LoadParams()):
    """The learned trajectory of every trial from ``start`` on the paper model (Fig. 5)."""
    planner = GreedyPlanner(PsiBatch(psi_trials), FINE_GRID, PaperModel(load))
    starts = np.repeat(make_state(start)[None], len(psi_trials), axis=0)
    arrival = ArrivalRule.for_load(load)
    return rollout(planner, PaperModel(load), starts, MAX_DURATION_S, arrival)


def mission(psi, waypoints: np.ndarray, start_position, simulator_name: str = 'paper',
            load: LoadParams = LoadParams(), seed: int = 0) -> list[dict]:
    """Fly the segments in turn, each from the previous segment's end state (swing
    included); per-segment metrics plus the segment's states in the world frame."""
    sim = make_simulator(simulator_name, load, seed)
    arrival = ArrivalRule.for_load(load)
    planner = GreedyPlanner(ValueFunction(psi), FINE_GRID, PaperModel(load))
    state = make_state(start_position)
    segments = []
    for k, goal in enumerate(np.asarray(waypoints, float)):
        relative = state.copy()
        relative[P] -= goal
        result = rollout(planner, sim, relative[None], MAX_DURATION_S, arrival)
        states, _ = result.trajectory(0)
        held = hold(sim, states[-1])[:, 0]
        world = states.copy()
        world[:, P] += goal
        summary = TrajectorySummary.of_states(states, sim.tau, bool(result.reached[0]), held)
        segments.append({
            'segment': k + 1, 'goal': goal.tolist(),
            **summary.as_dict('reached', 'arrival_time_s', 'final_distance_m',
                              'start_swing_deg', 'final_swing_deg', 'max_swing_deg',
                              'residual_swing_deg'),
            'states': world})
        state = world[-1]
    return segments
