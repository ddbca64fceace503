"""``swingfree evaluate --experiment NAME``: run an experiment, write its tables and figures.

Experiments: ``table2``, ``baselines``, ``trajectories``, ``waypoints``, ``disturbances``,
``front``.
Each writes ``NAME.md`` and ``NAME.json`` (and PNG figures) into the output directory and
returns what it wrote in the JSON, for ``--json``. Deterministic given the seed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..dynamics.state import make_state
from ..planning.psi_file import load_psi
from ..yaml_io import load_yaml
from . import plots
from .experiments import compare_baselines, mission, table2, trajectories

__all__ = ['EXPERIMENTS', 'run_experiment']

METRICS = ('arrival_time_s', 'final_distance_m', 'final_swing_deg', 'max_swing_deg',
           'residual_swing_deg')


def _fmt(stat: dict, digits: int = 2) -> str:
    if stat['mean'] is None:
        return '-'
    return f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f}"


def _table2(args, out: Path, progress) -> dict:
    psi = load_psi(args.psi_3d)['trials']
    if args.trials:
        psi = psi[:args.trials]
    rows = table2(psi, seed=args.seed, start_sets=args.start_sets, simulators=args.simulators,
                  progress=progress)
    lines = [f'# Table II: {len(psi)} learned psi per row (params/psi_3d.yaml), '
             f'fine 121^3 action set, 50 Hz, 15 s, seed {args.seed}', '',
             '| start | simulator | reached % | arrival time [s] | final distance [m] | '
             'final swing [deg] | max swing [deg] | residual swing [deg] |',
             '|---|---|---|---|---|---|---|---|']
    for r in rows:
        lines.append(f"| {r['start_set']} | {r['simulator']} | {r['reached_pct']:.0f} | "
                     + ' | '.join(_fmt(r[m], 3 if 'distance' in m else 2) for m in METRICS)
                     + ' |')
    (out / 'table2.md').write_text('\n'.join(lines) + '\n')
    (out / 'table2.json').write_text(json.dumps(rows, indent=1))
    return {'rows': rows, 'files': [str(out / 'table2.md'), str(out / 'table2.json')]}


def _runs_table(runs, tau: float) -> tuple[list[dict], list[str]]:
    metrics = [r.metrics(tau) for r in runs]
    lines = ['| method | reached | duration [s] | final distance [m] | final swing [deg] | '
             'max swing [deg] | residual swing [deg] | max speed [m/s] |',
             '|---|---|---|---|---|---|---|---|']
    for m in metrics:
        lines.append(f"| {m['method']} | {m['reached']} | {m['duration_s']:.2f} | "
                     f"{m['final_distance_m']:.4f} | {m['final_swing_deg']:.2f} | "
                     f"{m['max_swing_deg']:.2f} | {m['residual_swing_deg']:.2f} | "
                     f"{m['max_speed_m_s']:.2f} |")
    return metrics, lines


def _baselines(args, out: Path, progress) -> dict:
    psi = load_psi(args.psi_3d)['mean']
    start = make_state((-2.0, -2.0, 1.0))
    result: dict = {'tables': {}, 'files': []}
    lines = ['# Baselines from (-2,-2,1): learned (mean psi_3d) vs cubic, DP, ZV, ZVD of the '
             'same duration', '']
    for sim in args.simulators:
        runs = compare_baselines(psi, start, sim, seed=args.seed)
        metrics, table = _runs_table(runs, 0.02)
        result['tables'][sim] = metrics
        png = out / f'baselines_{sim}.png'
        plots.plot_methods(png, runs, 0.02, f'(-2,-2,1) to the goal, {sim} simulator')
        result['files'].append(str(png))
        lines += [f'## {sim} simulator', '', *table, '', f'![{sim}]({png.name})', '']
        if progress:
            progress(1)
    (out / 'baselines.md').write_text('\n'.join(lines))
    (out / 'baselines.json').write_text(json.dumps(result['tables'], indent=1))
    result['files'] += [str(out / 'baselines.md'), str(out / 'baselines.json')]
    return result


def _trajectories(args, out: Path, progress) -> dict:
    psi = load_psi(args.psi_3d)['trials']
    if args.trials:
        psi = psi[:args.trials]
    result = trajectories(psi)
    png = out / 'trajectories.png'
    plots.plot_trials(png, result, f'{len(psi)} learned psi from (-2,-2,1), paper model')
    summary: dict = {'trials': len(psi), 'reached_pct': float(100 * result.reached.mean()),
               'arrival_time_s': [float(x) for x in result.arrival_time],
               'files': [str(png)]}
    (out / 'trajectories.json').write_text(json.dumps(summary, indent=1))
    (out / 'trajectories.md').write_text(
        f"# Trajectories of {len(psi)} learned psi from (-2,-2,1)\n\n"
        f"{summary['reached_pct']:.0f}% reached; arrival "
        f"{np.nanmin(result.arrival_time):.2f}-{np.nanmax(result.arrival_time):.2f} s.\n\n"
        f'![trajectories]({png.name})\n')
    summary['files'] += [str(out / 'trajectories.json'), str(out / 'trajectories.md')]
    if progress:
        progress(1)
    return summary


def _waypoints(args, out: Path, progress) -> dict:
    psi = load_psi(args.psi_2d)['mean']
    doc = load_yaml(args.mission, 'mission file')
    waypoints = np.asarray(doc['waypoints'], float)
    start = doc.get('start', [-1.0, -1.0, 1.0])
    segments = mission(psi, waypoints, start, seed=args.seed)
    png = out / 'waypoints.png'
    plots.plot_mission(png, segments, start, 'nine-segment mission, psi_2d on the 121^3 set')
    keys = ('segment', 'goal', 'reached', 'arrival_time_s', 'final_distance_m',
            'start_swing_deg', 'final_swing_deg', 'max_swing_deg', 'residual_swing_deg')
    rows = [{k: s[k] for k in keys} for s in segments]
    lines = ['# Nine-segment mission (params/mission_9.yaml), mean psi_2d, paper model', '',
             '| segment | goal [m] | reached | time [s] | final distance [m] | swing at start '
             '[deg] | max swing [deg] | residual swing [deg] |',
             '|---|---|---|---|---|---|---|---|']
    for r in rows:
        lines.append(f"| {r['segment']} | {tuple(r['goal'])} | {r['reached']} | "
                     f"{r['arrival_time_s']:.2f} | {r['final_distance_m']:.3f} | "
                     f"{r['start_swing_deg']:.2f} | {r['max_swing_deg']:.2f} | "
                     f"{r['residual_swing_deg']:.2f} |")
    lines += ['', f'![mission]({png.name})', '']
    (out / 'waypoints.md').write_text('\n'.join(lines))
    (out / 'waypoints.json').write_text(json.dumps(rows, indent=1))
    if progress:
        progress(1)
    return {'segments': rows, 'files': [str(png), str(out / 'waypoints.md'),
                                        str(out / 'waypoints.json')]}


def _disturbances(args, out: Path, progress) -> dict:
    from .disturbance_report import disturbance_report
    psi = load_psi(args.psi_3d)['mean']
    doc = load_yaml(args.mission, 'mission file')
    return disturbance_report(psi, np.asarray(doc['waypoints'], float),
                              doc.get('start', [-1.0, -1.0, 1.0]), out, progress=progress,
                              plant=args.plant)


def _front(args, out: Path, progress) -> dict:
    from .front_report import front_report
    return front_report(load_psi(args.psi_3d)['mean'], load_psi(args.psi_coupled)['mean'],
                        args.start_sets, args.simulators, out, seed=args.seed,
                        trials=args.trials, budgets=args.budgets,
                        progress=progress)


def _disturbance_jobs(args) -> int:
    from .disturbance_report import JOBS
    return JOBS


# name: (run, how many parts it reports as done, from the arguments)
EXPERIMENTS = {'table2': (_table2, lambda a: len(a.start_sets) * len(a.simulators)),
               'baselines': (_baselines, lambda a: len(a.simulators)),
               'trajectories': (_trajectories, lambda a: 1),
               'waypoints': (_waypoints, lambda a: 1),
               'disturbances': (_disturbances, _disturbance_jobs),
               'front': (_front, lambda a: len(a.start_sets) * len(a.simulators))}


def run_experiment(name: str, args, out: Path, progress=None) -> dict:
    """Run one experiment; ``progress(n)`` is called as its parts finish."""
    out.mkdir(parents=True, exist_ok=True)
    return EXPERIMENTS[name][0](args, out, progress)
