"""Approximate value iteration (AVI) of the paper, Section III-A.

Iteration ``k`` draws ``n_k`` states uniformly from the sampling box, computes the targets
``y_i = R(s_i) + gamma * max_{a in A} psi_k . F(P(s_i, a))`` and fits ``psi_{k+1}`` to them by
least squares on ``F(s_i)``. The maximization uses the exact grid argmax of
:mod:`swingfree_core.argmax` (the same action the full enumeration picks, at a fraction of the
cost). Deviations from the paper and the reasons are in ``docs/method.md``:

* the fit is constrained to ``psi <= 0`` (Proposition A.1 demands it of the result);
* a trial's psi is the mean of the iterates over the last ``tail_fraction`` of iterations.

The same loop learns the coupled value function (``features: coupled``,
:mod:`swingfree_core.planning.coupled_value`) from a quadratic reward, fitted with both
quadratic forms negative semidefinite. Its maximization can be ``continuous``: the concave
quadratic's own maximizer over unbounded actions, in closed form. Its sampling box is kept
small enough that this maximizer mostly lies inside the action bounds, so the value learned
is that of the unsaturated problem, which the greedy planner then projects onto the grid.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

from ..dynamics.models import PaperModel
from ..dynamics.state import STATE_DIM, LoadParams
from ..errors import ConfigError
from ..yaml_io import load_yaml
from .actions import ActionGrid
from .argmax import affine_decomposition, brute_force_argmax, exact_grid_argmax, quadratic_form
from .coupled_value import (
    N_COUPLED,
    CoupledValue,
    QuadraticReward,
    coupled_features,
    fit_negative_definite,
)
from .value import Reward, ValueFunction, features

__all__ = ['TrainingConfig', 'TrialResult', 'run_trial', 'train', 'fit_psi']


@dataclass(frozen=True)
class TrainingConfig:
    """One learning configuration, the paper's Table I (``params/train_*.yaml``).

    Attributes
    ----------
    name : label written into the psi file
    gamma : discount per 20 ms step
    actions : action grid used for the max over actions
    box_min, box_max : sampling box, 10 components (m, m/s, rad, rad/s)
    iterations : AVI iterations per trial
    trials : independent learnings
    samples_initial : samples in the first iteration
    samples_growth : extra samples per iteration (0: constant)
    fit : ``nonpositive`` (least squares with psi <= 0) or ``unconstrained``
    tail_fraction : the trial's psi is the mean of the last fraction of iterates
    reward : reward constants (:class:`Reward` for the paper's features,
        :class:`QuadraticReward` for the coupled ones)
    load : cable and gravity of the planning model
    features : ``paper`` (4 squared norms) or ``coupled`` (13, with cross terms)
    maximize : ``grid`` (exact max over ``actions``) or ``continuous`` (the unbounded
        maximizer; coupled features only)
    """

    name: str = '3d'
    gamma: float = 0.9
    actions: ActionGrid = ActionGrid(step=0.5)
    box_min: tuple = (-1, -1, -1, -3, -3, -3, -0.1745, -0.1745, -10, -10)
    box_max: tuple = (1, 1, 1, 3, 3, 3, 0.1745, 0.1745, 10, 10)
    iterations: int = 1000
    trials: int = 100
    samples_initial: int = 200
    samples_growth: float = 1.8
    fit: str = 'nonpositive'
    tail_fraction: float = 0.5
    reward: Reward | QuadraticReward = field(default_factory=Reward)
    load: LoadParams = field(default_factory=LoadParams)
    features: str = 'paper'
    maximize: str = 'grid'

    def __post_init__(self) -> None:
        fits = {'paper': ('nonpositive', 'unconstrained'), 'coupled': ('negative_definite',)}
        if self.features not in fits:
            raise ConfigError(f"training config: features = {self.features!r} must be 'paper' "
                              "or 'coupled'")
        if self.fit not in fits[self.features]:
            raise ConfigError(f'training config: fit = {self.fit!r} does not suit features '
                              f'{self.features!r}: use one of {list(fits[self.features])}')
        if self.maximize not in ('grid', 'continuous') or \
                (self.maximize == 'continuous' and self.features != 'coupled'):
            raise ConfigError(f"training config: maximize = {self.maximize!r} must be 'grid', "
                              "or 'continuous' with the coupled features")
        reward_type = QuadraticReward if self.features == 'coupled' else Reward
        if not isinstance(self.reward, reward_type):
            raise ConfigError(f'training config: the {self.features} features need a '
                              f'{reward_type.__name__}')
        checks = [('gamma', self.gamma, 0.0 < self.gamma < 1.0, 'between 0 and 1 (exclusive)'),
                  ('iterations', self.iterations, self.iterations >= 1, 'at least 1'),
                  ('trials', self.trials, self.trials >= 1, 'at least 1'),
                  ('samples.initial', self.samples_initial, self.samples_initial >= 5,
                   'at least 5'),
                  ('samples.growth', self.samples_growth, self.samples_growth >= 0,
                   'at least 0'),
                  ('tail_fraction', self.tail_fraction, 0.0 < self.tail_fraction <= 1.0,
                   'in (0, 1]')]
        for name, value, ok, allowed in checks:
            if not ok:
                raise ConfigError(f'training config: {name} = {value!r} must be {allowed}')
        if len(self.box_min) != 10 or len(self.box_max) != 10 or \
                not all(lo < hi for lo, hi in zip(self.box_min, self.box_max)):
            raise ConfigError('training config: sampling_box needs min < max in every one of '
                              'the 10 components')

    def samples_at(self, k: int) -> int:
        """Number of samples drawn in iteration ``k`` (0-based)."""
        return int(round(self.samples_initial + self.samples_growth * k))

    @classmethod
    def from_yaml(cls, path: str | Path) -> 'TrainingConfig':
        doc = load_yaml(path, 'training config')
        box = doc['sampling_box']
        deg = np.pi / 180.0

        def box_vector(side: dict) -> tuple:
            unit = {'deg': deg, 'rad': 1.0}
            return tuple(
                list(map(float, side['position'])) + list(map(float, side['velocity']))
                + [float(x) * unit[box['swing_unit']] for x in side['swing']]
                + [float(x) * unit[box['swing_rate_unit']] for x in side['swing_rate']])

        samples = doc['samples']
        features = str(doc.get('features', 'paper'))
        reward_spec = doc.get('reward', {})
        return cls(
            name=str(doc['name']), gamma=float(doc['gamma']),
            actions=ActionGrid.from_dict(doc['actions']),
            box_min=box_vector(box['min']), box_max=box_vector(box['max']),
            iterations=int(doc['iterations']), trials=int(doc['trials']),
            samples_initial=int(samples['initial']), samples_growth=float(samples['growth']),
            fit=str(doc.get('fit', 'nonpositive' if features == 'paper'
                                else 'negative_definite')),
            tail_fraction=float(doc.get('tail_fraction', 0.5)),
            reward=_quadratic_reward(reward_spec) if features == 'coupled'
            else _reward_from_dict(reward_spec),
            load=LoadParams(**doc.get('load', {})), features=features,
            maximize=str(doc.get('maximize', 'grid')))


def _quadratic_reward(spec: dict) -> QuadraticReward:
    known = set(QuadraticReward.__dataclass_fields__)
    unknown = sorted(set(spec) - known)
    if unknown:
        raise ConfigError(f'unknown reward key(s) {unknown}; known: {sorted(known)}')
    return QuadraticReward(**{k: float(v) for k, v in spec.items()})


def _reward_from_dict(spec: dict) -> Reward:
    spec = dict(spec)
    if 'goal_altitude' in spec:
        raise ConfigError('reward.goal_altitude was replaced in version 0.2.0 by '
                         'reward.ground_z = -goal_altitude (the penalty fires where z < ground_z)')
    known = set(Reward.__dataclass_fields__)
    unknown = sorted(set(spec) - known)
    if unknown:
        raise ConfigError(f'unknown reward key(s) {unknown}; known: {sorted(known)}')
    if 'weights' in spec:
        spec['weights'] = tuple(float(w) for w in spec['weights'])
    return Reward(**spec)


@dataclass
class TrialResult:
    """Outcome of one trial: ``psi`` (k,) and the iterate history (iterations + 1, k)."""

    psi: np.ndarray
    history: np.ndarray
    seed: int


def fit_psi(F: np.ndarray, y: np.ndarray, fit: str) -> np.ndarray:
    """Least-squares psi (4,) of targets ``y`` (n,) on features ``F`` (n, 4)."""
    # Columns are scaled to unit norm so the solver sees a well-conditioned problem
    # (|eta|^2 is ~1e-2 while |eta_dot|^2 reaches 1e2).
    scale = np.linalg.norm(F, axis=0)
    scale[scale == 0] = 1.0
    A = F / scale
    if fit == 'unconstrained':
        x = np.linalg.lstsq(A, y, rcond=None)[0]
    elif fit == 'nonpositive':
        x = -nnls(-A, y)[0]
    else:
        raise ConfigError(f"fit must be 'nonpositive' or 'unconstrained', got {fit!r}")
    return x / scale


def _max_next_value(psi: np.ndarray, config: TrainingConfig, model, states: np.ndarray):
    """``max_a V_psi(P(s, a))`` for each state: over the configuration's action grid, or over
    unbounded actions (``maximize: continuous``)."""
    if not np.any(psi):
        return np.zeros(len(states))
    value: CoupledValue | ValueFunction
    if config.features == 'coupled':
        value = CoupledValue.unchecked(psi)
        if config.maximize == 'continuous':
            c, B = affine_decomposition(model, states)
            _, a_star = quadratic_form(value, c, B)
            return value(c + np.einsum('nij,nj->ni', B, a_star))
        concave = value.negative_definite
    else:
        value = ValueFunction.unchecked(psi)
        concave = bool(np.all(psi <= 0) and (psi[0] < 0 or psi[1] < 0))
    if concave:
        idx = exact_grid_argmax(value, config.actions, model, states)
    else:
        # A positive component (plain least squares can give one) or no position and
        # velocity term: the quadratic is not strictly concave, so enumerate the grid.
        idx = brute_force_argmax(value, config.actions, model, states)
    return value(model.step(states, config.actions.values(idx)))


def run_trial(config: TrainingConfig, seed: int, progress=None) -> TrialResult:
    """One independent learning from ``psi_0 = 0``; deterministic given ``seed``."""
    rng = np.random.default_rng(seed)
    model = PaperModel(config.load)
    lo, hi = np.asarray(config.box_min, float), np.asarray(config.box_max, float)
    coupled = config.features == 'coupled'
    feature_fn = coupled_features if coupled else features
    psi = np.zeros(N_COUPLED if coupled else 4)
    iterates = [psi.copy()]
    for k in range(config.iterations):
        states = rng.uniform(lo, hi, size=(config.samples_at(k), STATE_DIM))
        y = config.reward(states) + config.gamma * _max_next_value(psi, config, model, states)
        F = feature_fn(states)
        psi = fit_negative_definite(F, y, psi) if coupled else fit_psi(F, y, config.fit)
        iterates.append(psi.copy())
        if progress is not None:
            progress(1)
    history = np.array(iterates)
    tail = max(1, int(round(config.tail_fraction * config.iterations)))
    return TrialResult(psi=history[-tail:].mean(axis=0), history=history, seed=seed)


def _trial_worker(args):
    config, seed = args
    return run_trial(config, seed)


def train(config: TrainingConfig, seed: int = 0, trials: int | None = None,
          workers: int | None = None, on_trial_done=None) -> list[TrialResult]:
    """Run ``trials`` independent trials in ``workers`` processes; trial ``k`` uses seed
    ``seed + k``. ``on_trial_done(result)`` is called as each one finishes (in order)."""
    trials = config.trials if trials is None else int(trials)
    workers = workers or os.cpu_count() or 1
    jobs = [(config, seed + k) for k in range(trials)]
    results = []
    if workers == 1:
        for job in jobs:
            results.append(_trial_worker(job))
            if on_trial_done:
                on_trial_done(results[-1])
        return results
    # Spawned, not forked: the caller may have threads (numpy's, a progress bar's), and a fork
    # of a multi-threaded process can deadlock.
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context('spawn')) as pool:
        for result in pool.map(_trial_worker, jobs):
            results.append(result)
            if on_trial_done:
                on_trial_done(result)
    return results


def with_overrides(config: TrainingConfig, **changes) -> TrainingConfig:
    """A copy of ``config`` with some fields replaced (for experiments and tests)."""
    return replace(config, **changes)
