"""Run every benchmark in turn and print their JSON (`make bench`; about 20 minutes).

    python bench/run_all.py [--quick]

--quick shortens the long runs (recording 1 min, jitter 20 s, brute force 100 steps, each
minimum-time plan timed once) for a smoke check; the figures in docs/benchmarks.md come from
the full run.
"""

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true')
    args = parser.parse_args()
    q = args.quick
    runs = [
        [str(BIN / 'swingfree'), 'bench', '--json'] + (['--brute-steps', '100'] if q else []),
        [sys.executable, str(HERE / 'node_timing.py'), '--seconds', '20' if q else '60'],
        [sys.executable, str(HERE / 'tick_messages.py'), '--n', '5000' if q else '20000'],
        [sys.executable, str(HERE / 'synthetic_log.py'), '--minutes', '1' if q else '10'],
        [sys.executable, str(HERE / 'recording.py'), '--minutes', '1' if q else '10'],
        [sys.executable, str(HERE / 'min_time_cost.py'), '--repeats', '1' if q else '3'],
        [str(BIN / 'swingfree'), 'evaluate', '--experiment', 'table2', '--out',
         'out/bench/table2', '--json'],
    ]
    for cmd in runs:
        print(f"$ {' '.join(Path(c).name if c.startswith('/') else c for c in cmd)}",
              flush=True)
        subprocess.run(cmd, check=True)


if __name__ == '__main__':
    main()
