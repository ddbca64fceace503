"""``swingfree evaluate --experiment disturbances``: open loop, closed loop and DP/LQR
feedback under what a real flight meets, on the tracking vehicle with mocap.

Each case flies from (-2, -2, 1) to (0, 0, 1), and the nine-waypoint mission, with each
method; the figures come from the true (simulated) state. Residual swing is the largest swing
from 3 s to 6 s after arrival; under a steady wind the load hangs tilted by ``atan(w / g)``,
so the swing about the mean angle is reported too.
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from multiprocessing import get_context

import numpy as np

from ..dynamics.models import PaperModel
from ..dynamics.state import LoadParams
from ..planning.greedy import FINE_GRID, GreedyPlanner
from ..planning.value import ValueFunction
from .flight_sim import Disturbances, fly_waypoints

__all__ = ['CASES', 'COMPARED', 'EVIDENCE', 'SINGLE', 'run_case', 'run_all']

CASES = {
    'nominal': Disturbances(),
    'cable 0.45 m': Disturbances(cable_length=0.45),
    'cable 0.80 m': Disturbances(cable_length=0.80),
    '10 deg initial swing': Disturbances(initial_swing_deg=(7.07, 7.07)),
    'knock 40 deg/s at 3 s': Disturbances(knock_at=3.0),
    'wind 0.3 m/s^2': Disturbances(wind=(0.3, 0.0, 0.0)),
    'gusts 0.3 m/s^2': Disturbances(gust=0.3),
    'latency 20 ms': Disturbances(latency=0.02),
    'latency 50 ms': Disturbances(latency=0.05),
    'noise 1 mm': Disturbances(noise_std=0.001),
    'noise 3 mm': Disturbances(noise_std=0.003),
    'dropout 10%': Disturbances(dropout=0.1),
    'latency 20 ms + noise 1 mm': Disturbances(latency=0.02, noise_std=0.001),
    'latency 50 ms + noise 3 mm': Disturbances(latency=0.05, noise_std=0.003),
}
COMPARED = ('open_loop', 'closed_loop', 'dp')
# Variants of the closed loop flown on the single flight only, as evidence for its design.
EVIDENCE = ('closed_loop_measured', 'closed_loop_window')
SINGLE = ((-2.0, -2.0, 1.0), [(0.0, 0.0, 1.0)])


def _row(segments, method: str, case: str, scenario: str) -> dict:
    def worst(key):
        values = [getattr(s, key) for s in segments]
        finite = [v for v in values if v is not None and math.isfinite(v)]
        return round(max(finite), 4) if len(finite) == len(values) else None

    arrivals = [s.arrival_time_s for s in segments]
    return {'case': case, 'method': method, 'scenario': scenario,
            'max_swing_deg': worst('max_swing_deg'),
            'residual_swing_deg': worst('residual_swing_deg'),
            'residual_about_mean_deg': worst('residual_about_mean_deg'),
            'arrival_time_s': (round(sum(arrivals), 3) if all(a is not None for a in arrivals)
                               else None),
            'final_distance_m': worst('final_distance_m'),
            'segments': len(segments)}


def run_case(psi, case: str, method: str, scenario: str, mission=None, start=None,
             cable_length: float = 0.62, plant: str = 'point') -> dict:
    """One row of the table: ``scenario`` is 'single' or 'mission' (worst over its
    segments; arrival time summed); ``plant``: the simulated vehicle."""
    load = LoadParams(cable_length=cable_length)
    planner = GreedyPlanner(ValueFunction(np.asarray(psi, float)), FINE_GRID, PaperModel(load))
    begin, goals = SINGLE if scenario == 'single' else (start, mission)
    segments = fly_waypoints(planner, begin, goals, method, replace(CASES[case], plant=plant))
    return {**_row(segments, method, case, scenario), 'plant': plant}


def _run_one(job):
    return run_case(*job)


def run_all(psi, mission, start, cases=None, methods=COMPARED, evidence=EVIDENCE,
            workers: int = 2, progress=None, plant: str = 'point') -> list[dict]:
    """Every case with every method, on the single flight and the mission, in worker
    processes (spawned: the parent may hold threads)."""
    cases = list(cases or CASES)
    jobs: list[tuple] = [(psi, c, m, 'single', None, None, 0.62, plant) for c in cases
                         for m in methods + evidence]
    jobs += [(psi, c, m, 'mission', np.asarray(mission).tolist(), list(start), 0.62, plant)
             for c in cases for m in methods]
    rows = []
    if workers <= 1:
        for job in jobs:
            rows.append(_run_one(job))
            if progress:
                progress(1)
        return rows
    with ProcessPoolExecutor(workers, mp_context=get_context('spawn')) as pool:
        for row in pool.map(_run_one, jobs):
            rows.append(row)
            if progress:
                progress(1)
    return rows
