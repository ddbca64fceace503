"""Tables and figures of the disturbances experiment (``disturbances.md``, ``.json``,
``disturbances.png``, ``disturbances_knock.png``)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..dynamics.models import PaperModel
from ..dynamics.state import LoadParams
from ..planning.greedy import FINE_GRID, GreedyPlanner
from ..planning.value import ValueFunction
from .disturbances import CASES, COMPARED, EVIDENCE, SINGLE, run_all
from .flight_sim import fly_waypoints

__all__ = ['disturbance_report', 'JOBS', 'fmt']

JOBS = len(CASES) * (2 * len(COMPARED) + len(EVIDENCE))
PLANTS = {'point': 'tracking vehicle (PD + lag + rigid pendulum)',
          'mujoco': 'MuJoCo quadrotor (rotors, cascaded control, slack-capable cable)'}
NAMES = {'open_loop': 'open loop', 'closed_loop': 'closed loop', 'dp': 'DP/LQR feedback',
         'closed_loop_measured': 'closed loop, measured p and v',
         'closed_loop_window': 'closed loop, least-squares estimator'}


def fmt(x, digits=2) -> str:
    """A table cell: ``x`` to ``digits`` decimals, '-' for None."""
    return '-' if x is None else f'{x:.{digits}f}'


def _table(rows: list[dict], scenario: str, methods) -> list[str]:
    lines = ['| case | ' + ' | '.join(NAMES[m] for m in methods) + ' |',
             '|---|' + '---|' * len(methods)]
    by = {(r['case'], r['method']): r for r in rows if r['scenario'] == scenario}
    for case in CASES:
        cells = []
        for m in methods:
            r = by.get((case, m))
            if r is None:
                cells.append('')
                continue
            cells.append(f"{fmt(r['max_swing_deg'])} / **{fmt(r['residual_swing_deg'])}** / "
                         f"{fmt(r['arrival_time_s'])} / {fmt(r['final_distance_m'], 3)}")
        lines.append(f'| {case} | ' + ' | '.join(cells) + ' |')
    return lines


def _plot_residuals(path: Path, rows: list[dict]) -> None:
    from .plots import _pyplot, _save
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5), sharey=True)
    cases = list(CASES)
    y = np.arange(len(cases))
    for ax, scenario in zip(axes, ('single', 'mission')):
        by = {(r['case'], r['method']): r for r in rows if r['scenario'] == scenario}
        for k, m in enumerate(COMPARED):
            vals = [by[(c, m)]['residual_swing_deg'] if (c, m) in by else None for c in cases]
            vals = [np.nan if v is None else max(v, 1e-3) for v in vals]
            ax.barh(y + (k - 1) * 0.27, vals, height=0.27, label=NAMES[m])
        ax.axvline(0.3, color='k', lw=0.8, ls='--')
        ax.set_xscale('log')
        ax.set_xlabel('residual swing, 3-6 s after arrival [deg] (log)')
        ax.set_title('(-2,-2,1) to (0,0,1)' if scenario == 'single'
                     else 'nine-waypoint mission (worst segment)')
    axes[0].set_yticks(y, cases)
    axes[0].invert_yaxis()
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc='lower center', ncol=3)
    _save(fig, path, rect=(0, 0.05, 1, 1))


def _plot_knock(path: Path, psi, plant: str) -> None:
    from .plots import _pyplot, _save
    plt = _pyplot()
    planner = GreedyPlanner(ValueFunction(np.asarray(psi, float)), FINE_GRID,
                            PaperModel(LoadParams()))
    fig, ax = plt.subplots(figsize=(9, 4))
    for m in COMPARED:
        case = replace(CASES['knock 40 deg/s at 3 s'], plant=plant)
        (seg,) = fly_waypoints(planner, SINGLE[0], SINGLE[1], m, case, keep_series=True)
        ax.plot(seg.series['t'], seg.series['swing_deg'], label=NAMES[m], lw=1.2)
    ax.axvline(3.0, color='k', lw=0.8, ls=':')
    ax.text(3.05, ax.get_ylim()[1] * 0.92, 'knock, 40 deg/s')
    ax.set_xlabel('time [s]')
    ax.set_ylabel('true swing |eta| [deg]')
    ax.set_title(f"(-2,-2,1) to (0,0,1) on the {PLANTS[plant].split(' (')[0]}, knocked at 3 s")
    ax.legend()
    _save(fig, path)


def disturbance_report(psi, mission, start, out: Path, workers: int = 2,
                       progress=None, plant: str = 'point') -> dict:
    rows = run_all(psi, mission, start, workers=workers, progress=progress, plant=plant)
    (out / 'disturbances.json').write_text(json.dumps(rows, indent=1))
    _plot_residuals(out / 'disturbances.png', rows)
    _plot_knock(out / 'disturbances_knock.png', psi, plant)
    lines = [f'# Disturbances on the {PLANTS[plant]}: open loop, closed loop, DP/LQR feedback',
             '', f'{PLANTS[plant][0].upper()}{PLANTS[plant][1:]}, mocap at 100 Hz, mean psi_3d. '
             'Each cell: max swing [deg] / **residual swing** [deg] (largest 3-6 s after '
             'arrival) / arrival time [s] / final distance [m]; `-`: never arrived (slow '
             'and within the radius) or no 3-6 s window.', '',
             '## (-2, -2, 1) to (0, 0, 1)', '']
    lines += _table(rows, 'single', COMPARED)
    lines += ['', '## Nine-waypoint mission (worst segment; arrival time summed)', '']
    lines += _table(rows, 'mission', COMPARED)
    lines += ['', '## Closed-loop variants (single flight)', '']
    lines += _table(rows, 'single', ('closed_loop',) + EVIDENCE)
    wind = [r for r in rows if r['case'].startswith('wind') and r['scenario'] == 'single']
    lines += ['', 'Swing about the mean angle under the steady wind (the tilt removed): ' +
              ', '.join(f"{NAMES[r['method']]} {fmt(r['residual_about_mean_deg'])}"
                        for r in wind) + ' deg.', '',
              '![residual swing per case](disturbances.png)', '',
              '![knock](disturbances_knock.png)', '']
    (out / 'disturbances.md').write_text('\n'.join(lines))
    return {'rows': rows, 'files': [str(out / n) for n in (
        'disturbances.md', 'disturbances.json', 'disturbances.png', 'disturbances_knock.png')]}
