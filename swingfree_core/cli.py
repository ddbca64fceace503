"""``swingfree``: learn, plan and measure from the command line.

Every sub-command prints a human summary, or JSON with ``--json``. Errors in the user's input
(a bad psi file, a bad config) print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import __version__
from .cli_args import COUNT, check_writable, number_arg
from .cli_plan import add_plan, cmd_plan
from .errors import ConfigError, SwingfreeError
from .resources import params_dir

__all__ = ['main']


def _add_train(sub) -> None:
    p = sub.add_parser('train', help='learn psi by approximate value iteration')
    p.add_argument('--config', required=True, type=Path, help='training config (YAML)')
    p.add_argument('--trials', type=COUNT, help='number of trials (default: the config)')
    p.add_argument('--iterations', type=COUNT,
                   help='iterations per trial (default: the config)')
    p.add_argument('--workers', type=number_arg(1, 256, int), default=None,
                   help='parallel processes (default: cores)')
    p.add_argument('--seed', type=int, default=0, help='trial k uses seed + k')
    p.add_argument('--out', required=True, type=Path, help='psi file to write (YAML)')
    p.add_argument('--history', type=Path, help='also write the psi history (.npz)')
    p.add_argument('--plot', type=Path, help='also plot |psi| over iterations (PNG)')
    p.add_argument('--json', action='store_true', help='print the result as JSON')


def _add_evaluate(sub) -> None:
    from .evaluation.experiments import ALL_SIMULATORS, SIMULATORS, START_SETS
    from .evaluation.front import BUDGETS_DEG
    from .evaluation.reports import EXPERIMENTS
    p = sub.add_parser('evaluate', help="reproduce the paper's experiments")
    p.add_argument('--experiment', required=True, choices=sorted(EXPERIMENTS))
    p.add_argument('--trials', type=COUNT, default=None, help='use the first N trials only')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--out', type=Path, default=Path('out/evaluation'), help='output directory')
    p.add_argument('--psi-3d', type=Path, default=_params('psi_3d.yaml'))
    p.add_argument('--psi-2d', type=Path, default=_params('psi_2d.yaml'))
    p.add_argument('--psi-coupled', type=Path, default=_params('psi_coupled.yaml'))
    p.add_argument('--mission', type=Path, default=_params('mission_9.yaml'))
    p.add_argument('--simulators', nargs='+', choices=ALL_SIMULATORS, default=list(SIMULATORS),
                   help="table2, baselines, front: the simulators (default: the paper's three); "
                        'mujoco is the physics plant')
    p.add_argument('--start-sets', nargs='+', choices=START_SETS, default=list(START_SETS),
                   help='table2, front: the start sets')
    p.add_argument('--budgets', nargs='+', type=number_arg(0.0, 80.0), default=None,
                   metavar='DEG', help="front: the coupled planner's swing budgets [deg], 0 "
                   f"for none (default: {' '.join(f'{b:g}' for b in BUDGETS_DEG)})")
    p.add_argument('--plant', choices=('point', 'mujoco'), default='point',
                   help='disturbances: the simulated vehicle')
    p.add_argument('--json', action='store_true')


def _params(name: str) -> Path:
    return params_dir() / name


def _add_logs(sub) -> None:
    p = sub.add_parser('compare', help='flown swing against predicted swing, from flight logs')
    p.add_argument('flights', nargs='+', type=Path,
                   help='flight logs: our .mcap files, any .mcap, or ros2 bag directories')
    p.add_argument('--out', type=Path, default=None, help='directory for the PNG figures')
    p.add_argument('--html', type=Path, default=None, metavar='FILE',
                   help='also write one self-contained HTML page: summary table and figures')
    p.add_argument('--json', action='store_true')
    p = sub.add_parser('recover', help='make a valid, indexed MCAP of a truncated flight log')
    p.add_argument('file', type=Path)
    p.add_argument('--out', required=True, type=Path, help='repaired file (must not exist)')
    p.add_argument('--json', action='store_true')


def _add_bench(sub) -> None:
    p = sub.add_parser('bench', help='measure planning and learning speed')
    p.add_argument('--brute-steps', type=int, default=None,
                   help='brute-force only the first N steps of the trajectory (default: all)')
    p.add_argument('--training-iterations', type=int, default=1000)
    p.add_argument('--json', action='store_true')


def _cmd_train(args) -> int:
    from tqdm import tqdm

    from .planning.learning import TrainingConfig, train, with_overrides
    from .planning.training_io import save_training

    check_writable(args.out)  # before training, not after
    try:
        config = TrainingConfig.from_yaml(args.config)
    except SwingfreeError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f'{args.config}: bad training config: {exc!r:.200}') from None
    if args.iterations:
        config = with_overrides(config, iterations=args.iterations)
    trials = args.trials or config.trials
    with tqdm(total=trials, desc=f'AVI {config.name}', unit='trial',
              disable=args.json or None) as bar:
        results = train(config, seed=args.seed, trials=trials, workers=args.workers,
                        on_trial_done=lambda r: (bar.update(1),
                                                 bar.set_postfix(psi=np.round(r.psi, 0))))
    summary = save_training(args.out, config, results, args)
    histories = np.stack([r.history for r in results])
    if args.history:
        args.history.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(args.history, history=histories,
                            seeds=np.array([r.seed for r in results]))
    if args.plot:
        from .evaluation.plots import plot_convergence
        plot_convergence(args.plot, histories, f'AVI {config.name}', config.features)
    checked = summary.get('trials_all_negative', summary.get('trials_negative_definite'))
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {args.out}: {summary['trials']} trials, mean psi {summary['mean']}")
        print(f"{'all psi_i < 0' if config.features == 'paper' else 'negative definite'} in "
              f"{checked} of {summary['trials']} trials")
    return 0 if checked == summary['trials'] else 1


def _cmd_evaluate(args) -> int:
    from tqdm import tqdm

    from .evaluation.reports import EXPERIMENTS, run_experiment
    with tqdm(total=EXPERIMENTS[args.experiment][1](args), desc=args.experiment, unit='part',
              disable=args.json or None) as bar:
        result = run_experiment(args.experiment, args, args.out, progress=bar.update)
    if args.json:
        print(json.dumps(result.get('rows', result)))
    else:
        for path in result['files']:
            print(f'wrote {path}')
        md = args.out / f'{args.experiment}.md'
        if md.exists():
            print(md.read_text())
    return 0


def _flight_sources(paths: list[Path]) -> list[Path]:
    """Each argument is a flight: a .mcap file or a rosbag2 directory (it has metadata.yaml).
    Any other directory stands for the .mcap flight logs in it."""
    out = []
    for path in paths:
        if path.is_dir() and not (path / 'metadata.yaml').exists():
            found = sorted(path.glob('*.mcap'))
            if not found:
                raise ConfigError(f'{path}: no .mcap flight logs in this directory')
            out += found
        else:
            out.append(path)
    return out


def _cmd_compare(args) -> int:
    from .evaluation.compare import compare_flight
    from .evaluation.plots import plot_flight_comparison
    from .logs.reader import read_flight_log
    results, bad, figures = [], [], {}
    with tempfile.TemporaryDirectory() as scratch:
        for flight in _flight_sources(args.flights):
            try:
                comparison = compare_flight(read_flight_log(flight, setpoints=False))
            except SwingfreeError as exc:  # one bad file must not hide the good flights
                bad.append({'source': str(flight), 'error': str(exc)})
                continue
            if args.out or args.html:
                folder = args.out or Path(scratch)
                folder.mkdir(parents=True, exist_ok=True)
                png = folder / f'{flight.stem or flight.name}_compare.png'
                plot_flight_comparison(png, comparison, f'{flight.name}: flown vs predicted')
                figures[comparison.summary['source']] = png.read_bytes()
                if args.out:
                    comparison.summary['plot'] = str(png)
            results.append(comparison.summary)
    if not results and len(bad) == 1:  # one flight asked for, and it is bad: an error
        raise ConfigError(bad[0]['error'])
    if args.html:
        from .evaluation.html_report import write_html_report
        write_html_report(args.html, results, figures, bad, 'swingfree flight report: ' +
                          ', '.join(str(p) for p in args.flights), __version__)
    status = (2 if not results else 1) if bad else 0
    if args.json:
        everything = results + bad
        print(json.dumps(everything if len(everything) > 1 else everything[0]))
        return status
    for entry in bad:
        print(f"skipped {entry['error']}", file=sys.stderr)
    if not results:
        return status
    print('swing [deg]: max during the flight / largest in the 3 s after it; arrival [s]; '
          "est err: rms of the node's swing estimate against the mocap")
    print(f"{'flight':<38} {'flown':>17} {'predicted':>17} {'cubic':>11} {'DP':>11} "
          f"{'rms err':>7} {'corr':>5} {'est err':>7}")
    notes = []
    for s in results:
        f, p = s['flown'], s['predicted']
        print(f"{Path(s['source']).name[:38]:<38} "
              f"{_num(f['max_swing_deg'], 5)}/{_num(f['residual_swing_deg'], 4)} "
              f"@{_num(f['arrival_time_s'], 5)} "
              f"{_num(p['max_swing_deg'], 5)}/{_num(p['residual_swing_deg'], 4)} "
              f"@{_num(p['arrival_time_s'], 5)} "
              f"{_num(s['cubic']['max_swing_deg'], 5)}/{_num(s['cubic']['residual_swing_deg'], 5)}"
              f" {_num(s['dp']['max_swing_deg'], 5)}/{_num(s['dp']['residual_swing_deg'], 5)} "
              f"{_num(s['swing_rms_error_deg'], 7)} {_num(s['swing_correlation'], 5)} "
              f"{_num(s.get('estimate_rms_error_deg'), 7)}")
        notes += [f"{Path(s['source']).name}: {n}" for n in s['notes']]
    for note in notes:
        print(f'note: {note}')
    if args.out:
        print(f'plots: {args.out}/*_compare.png')
    if args.html:
        print(f'report: {args.html}')
    return status


def _num(value, width: int) -> str:
    return f'{value:>{width}.2f}' if isinstance(value, (int, float)) else f"{'-':>{width}}"


def _cmd_recover(args) -> int:
    from .logs.recover import recover
    if args.out.exists():
        raise ConfigError(f'{args.out} exists; choose another --out')
    result = recover(args.file, args.out)
    if args.json:
        print(json.dumps(result))
    else:
        state = 'was truncated' if result['truncated'] else 'was complete'
        if result['messages'] == 0:
            print(f'{args.file} {state}: nothing recorded (no message reached the disk); '
                  f'wrote its header and metadata to {args.out}')
        else:
            print(f"{args.file} {state}: wrote {result['messages']} messages on "
                  f"{result['channels']} channels to {args.out}")
    return 0


def _cmd_bench(args) -> int:
    from .evaluation.speed import run_benchmarks
    report = run_benchmarks(brute_steps=args.brute_steps,
                            training_iterations=args.training_iterations)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for section, values in report.items():
            print(f'[{section}]')
            for key, val in values.items():
                print(f'  {key}: {val}')
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='swingfree', description=__doc__.splitlines()[0])
    parser.add_argument('--version', action='version', version=f'swingfree {__version__}')
    sub = parser.add_subparsers(dest='command', required=True)
    _add_train(sub)
    add_plan(sub)
    _add_evaluate(sub)
    _add_logs(sub)
    _add_bench(sub)
    return parser


COMMANDS = {'train': _cmd_train, 'plan': cmd_plan, 'evaluate': _cmd_evaluate,
            'compare': _cmd_compare, 'recover': _cmd_recover, 'bench': _cmd_bench}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except (SwingfreeError, OSError) as exc:
        print(f'swingfree {args.command}: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
