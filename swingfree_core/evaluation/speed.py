"""Benchmarks of the core (``swingfree bench``): planning speed against brute force, and the
cost of one learning trial. Figures are medians; ratios are measured side by side in one run.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import platform
import resource
import statistics
import time

import numpy as np

from ..defaults import MAX_DURATION_S
from ..dynamics.models import PaperModel
from ..dynamics.state import make_state
from ..planning.argmax import brute_force_argmax
from ..planning.arrival import ArrivalRule
from ..planning.greedy import FINE_GRID, GreedyPlanner
from ..planning.learning import TrainingConfig, run_trial, with_overrides
from ..planning.rollout import rollout
from ..planning.value import ValueFunction

__all__ = ['machine_info', 'bench_planning', 'bench_training', 'run_benchmarks']

# A psi in the learned band (docs/method.md); the benchmark needs no trained file.
BENCH_PSI = (-99000.0, -1320.0, -316000.0, -1060.0)
NEVER_ARRIVE = ArrivalRule(radius=0.0, speed=0.0, swing_deg=0.0)


def machine_info() -> dict:
    model = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo') as fh:
            for line in fh:
                if line.startswith('model name'):
                    model = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return {'cpu': model, 'cores': os.cpu_count(), 'python': platform.python_version(),
            'numpy': np.__version__}


def bench_planning(repeats: int = 7, brute_steps: int | None = None) -> dict:
    """One 15 s (750-step) trajectory from (-2,-2,1) on the fine 121^3 grid.

    The fast path plans it ``repeats`` times (median reported); the brute force then chooses
    the action at each of the same states (the first ``brute_steps`` if given) and must agree.
    """
    planner = GreedyPlanner(ValueFunction(BENCH_PSI), FINE_GRID)
    model = PaperModel()
    start = make_state((-2.0, -2.0, 1.0))[None]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = rollout(planner, model, start, MAX_DURATION_S, NEVER_ARRIVE)
        times.append(time.perf_counter() - t0)
    states, actions = result.trajectory(0)
    steps = len(actions) if brute_steps is None else min(brute_steps, len(actions))
    brute_times, mismatches = [], 0
    for k in range(steps):
        t0 = time.perf_counter()
        idx = brute_force_argmax(planner.value, FINE_GRID, model, states[k:k + 1])
        brute_times.append(time.perf_counter() - t0)
        mismatches += int(np.any(FINE_GRID.values(idx[0]) != actions[k]))
    fast_step = statistics.median(times) / len(actions)
    brute_step = statistics.median(brute_times)
    return {
        'trajectory_steps': len(actions),
        'fast_trajectory_ms_median': round(1e3 * statistics.median(times), 2),
        'fast_per_step_us': round(1e6 * fast_step, 1),
        'brute_force_steps_timed': steps,
        'brute_force_per_step_ms_median': round(1e3 * brute_step, 2),
        'brute_force_trajectory_s_estimate': round(brute_step * len(actions), 1),
        'speedup_brute_over_fast': round(brute_step / fast_step, 0),
        'action_mismatches': mismatches,
    }


def _training_child(iterations: int, queue) -> None:
    config = with_overrides(TrainingConfig(), iterations=iterations)
    t0 = time.perf_counter()
    result = run_trial(config, seed=0)
    elapsed = time.perf_counter() - t0
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    queue.put({'seconds': elapsed, 'peak_rss_mib': peak_kib / 1024.0,
               'psi': result.psi.tolist()})


def bench_training(iterations: int = 1000) -> dict:
    """One 3D-configuration trial in a fresh process (one core): wall time and peak RSS."""
    ctx = mp.get_context('spawn')
    queue = ctx.Queue()
    proc = ctx.Process(target=_training_child, args=(iterations, queue))
    proc.start()
    out = queue.get()
    proc.join()
    samples = sum(TrainingConfig().samples_at(k) for k in range(iterations))
    return {'iterations': iterations, 'samples_total': samples,
            'trial_seconds': round(out['seconds'], 2),
            'peak_rss_mib': round(out['peak_rss_mib'], 1),
            'psi': [round(x, 1) for x in out['psi']]}


def run_benchmarks(brute_steps: int | None = None, training_iterations: int = 1000) -> dict:
    return {'machine': machine_info(), 'planning': bench_planning(brute_steps=brute_steps),
            'training': bench_training(training_iterations)}
