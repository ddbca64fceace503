"""``swingfree evaluate --experiment front``: the time-against-swing front, its table and
figures (one per simulator, one panel per start set)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .disturbance_report import fmt
from .front import (
    BASELINES,
    BUDGETS_DEG,
    COUPLED_METHODS,
    MIN_TIME_S,
    FrontCase,
    front_verdict,
    run_front,
)

__all__ = ['front_report', 'front_cases', 'render_front']

#: Trials per case: random start sets and the noisy simulator average over these.
TRIALS = {'random': 20, 'noisy': 20, 'mujoco': 4}
MARKERS = {'paper preset': ('*', 'k'), 'coupled': ('o', 'tab:red'),
           'coupled, pendulum model': ('D', 'tab:orange'),
           'coupled, minimum time': ('P', 'tab:brown'),
           'coupled, pendulum model, minimum time': ('X', 'tab:pink'), 'DP': ('s', 'tab:blue'),
           'ZV': ('^', 'tab:green'), 'ZVD': ('v', 'tab:olive'), 'cubic': ('x', 'tab:gray'),
           'minimum jerk': ('+', 'tab:purple')}


def front_cases(start_sets, simulators, paper_psi, coupled_psi, seed: int = 0,
                trials: int | None = None, budgets=None) -> list[FrontCase]:
    """One case per simulator and start set; ``budgets`` [deg] (0: none) are the coupled
    planner's, :data:`BUDGETS_DEG` unless given."""
    budgets = BUDGETS_DEG if budgets is None else tuple(dict.fromkeys(map(float, budgets)))
    cases = []
    for sim in simulators:
        for start_set in start_sets:
            random = start_set.startswith('[')
            n = trials or (TRIALS['mujoco'] if sim == 'mujoco' and random else
                           TRIALS['random'] if random else
                           TRIALS['noisy'] if sim == 'noisy' else 1)
            cases.append(FrontCase(start_set, sim, n, tuple(map(float, paper_psi)),
                                   tuple(map(float, coupled_psi)), seed, budgets))
    return cases


def _label(row: dict) -> str:
    if row['method'] in COUPLED_METHODS:
        return 'no budget' if row['setting'] == 0 else f"{row['setting']:g} deg"
    if row['method'] == 'paper preset':
        return ''
    if row.get('paired'):
        return f"{row['setting']:g} s (a planner's time)"
    return f"{row['setting']:g} s"


def _plot(path: Path, rows: list[dict], simulator: str, start_sets) -> None:
    from .plots import _pyplot, _save
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(start_sets), figsize=(4.6 * len(start_sets), 4.2))
    axes = np.atleast_1d(axes)
    handles: dict = {}  # one legend entry per method drawn in any panel
    for ax, start_set in zip(axes, start_sets):
        for method, (marker, colour) in MARKERS.items():
            pts = sorted((r['arrival_time_s'], r['max_swing_deg']) for r in rows
                         if r['simulator'] == simulator and r['start_set'] == start_set
                         and r['method'] == method and r['arrival_time_s'] is not None
                         and r['reached_pct'] > 0)
            if not pts:
                continue
            t, s = zip(*pts)
            handles[method], = ax.plot(t, s, marker=marker, color=colour, label=method,
                                       linestyle='none' if method == 'paper preset' else '-',
                                       markersize=11 if method == 'paper preset' else 5)
        ax.set_title(f'{start_set}, {simulator}')
        ax.set_xlabel('arrival time [s]')
        ax.set_ylabel('max swing [deg]')
        ax.grid(True, alpha=0.3)
    order = [m for m in MARKERS if m in handles]
    # Below the panels: inside the first one it covered its curves.
    fig.legend([handles[m] for m in order], order, loc='lower center', fontsize=8,
               ncol=min(len(order), 5), frameon=False)
    _save(fig, path, rect=(0.0, 0.12, 1.0, 1.0))


def front_report(paper_psi, coupled_psi, start_sets, simulators, out: Path, seed: int = 0,
                 trials: int | None = None, budgets=None, progress=None) -> dict:
    cases = front_cases(start_sets, simulators, paper_psi, coupled_psi, seed, trials, budgets)
    return render_front(run_front(cases, progress=progress), start_sets, simulators, out)


def render_front(rows: list[dict], start_sets, simulators, out: Path) -> dict:
    """Write ``front.md``, ``front.json`` and a figure per simulator from the rows."""
    verdict = front_verdict(rows)
    files = []
    lines = ['# Time against swing, every method (`swingfree evaluate --experiment front`)', '',
             'Arrival time and max swing are means over the trials that arrived; the '
             "coupled planner at each swing budget (with the preset's 1.2 s terminal settle; "
             'without a budget, a 6 m goal horizon), the baselines at each duration, and DP '
             "and ZVD also at each of the planner's arrival times. "
             "On the simulators with the pendulum's physics the coupled planner runs twice: "
             "predicting with the paper's equations (`coupled`) and with the pendulum's "
             '(`coupled, pendulum model`, `planning_model: pendulum`). The rows `..., minimum '
             f'time` add the {MIN_TIME_S:g} s minimum-time approach '
             f'(`min_time_s: {MIN_TIME_S:g}`) to the preset.', '']
    for sim in simulators:
        png = out / f'front_{sim}.png'
        _plot(png, rows, sim, start_sets)
        files.append(str(png))
        lines += [f'## {sim}', '', f'![front on {sim}]({png.name})', '',
                  '| start | method | budget / duration | reached % | arrival [s] | '
                  'max swing [deg] (worst) | residual [deg] |', '|---|---|---|---|---|---|---|']
        for r in rows:
            if r['simulator'] != sim:
                continue
            lines.append(f"| {r['start_set']} | {r['method']} | {_label(r)} | "
                         f"{r['reached_pct']:.0f} | {fmt(r['arrival_time_s'])} | "
                         f"{fmt(r['max_swing_deg'])} ({fmt(r['worst_max_swing_deg'])}) | "
                         f"{fmt(r['residual_swing_deg'])} |")
        lines.append('')
    lines += ['## The coupled planner against DP and ZVD at its own arrival time', '',
              "Each flown for the planner's own arrival time, rounded to a 20 ms step, from "
              "the same starts (the rows marked \"a planner's time\" above); - where it did "
              'not arrive in every trial at that duration, or is beyond the action limits.', '',
              '| simulator | start | planner | budget | arrival [s] | max swing [deg] | '
              'DP [deg] | ZVD [deg] | no more swing |', '|---|---|---|---|---|---|---|---|---|']
    for v in verdict:
        answer = {True: 'yes', False: '**no**', None: '-'}[v['no_more_swing']]
        lines.append(f"| {v['simulator']} | {v['start_set']} | {v['method']} | {_label(v)} | "
                     f"{fmt(v['arrival_time_s'])} | {fmt(v['max_swing_deg'])} | "
                     f"{fmt(v['DP'])} | {fmt(v['ZVD'])} | {answer} |")
    (out / 'front.md').write_text('\n'.join(lines) + '\n')
    (out / 'front.json').write_text(json.dumps({'rows': rows, 'verdict': verdict}, indent=1))
    files += [str(out / 'front.md'), str(out / 'front.json')]
    assert set(BASELINES) <= set(MARKERS)
    compared = [v for v in verdict if v['no_more_swing'] is not None]
    return {'rows': len(rows), 'verdict_no_more_swing': sum(v['no_more_swing'] for v in compared),
            'verdict_compared': len(compared), 'files': files}
