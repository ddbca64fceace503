"""The message packages of the autopilots, for the bridge tests: the user's own when a sourced
workspace provides them, else the stand-ins of ``test/interfaces`` built with ``colcon build``.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGES = ('px4_msgs', 'crazyflie_interfaces')
BIN = Path(sys.executable).parent


def _prepend(env: dict, key: str, paths: list[Path]) -> None:
    old = env.get(key, '')
    env[key] = os.pathsep.join([str(p) for p in paths] + ([old] if old else []))


def message_environment(work: Path) -> dict[str, str]:
    """Environment for processes that import both packages (built under ``work`` if
    needed)."""
    env = dict(os.environ)
    if all(importlib.util.find_spec(p) is not None for p in PACKAGES):
        return env
    src = work / 'src'
    for package in PACKAGES:
        shutil.copytree(HERE / 'interfaces' / package, src / package)
    build_env = dict(env)
    _prepend(build_env, 'AMENT_PREFIX_PATH', [Path(sys.prefix)])
    _prepend(build_env, 'CMAKE_PREFIX_PATH', [Path(sys.prefix)])
    proc = subprocess.run(
        [str(BIN / 'colcon'), 'build', '--base-paths', str(src), '--build-base',
         str(work / 'build'), '--install-base', str(work / 'install'), '--cmake-args',
         f'-DPython3_EXECUTABLE={sys.executable}', '-DBUILD_TESTING=OFF'],
        cwd=work, env=build_env, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        logs = '\n'.join(p.read_text()[-3000:] for p in (work / 'log').rglob('stdout_stderr.log'))
        raise RuntimeError(f'colcon build of {PACKAGES} failed:\n{proc.stdout}\n{proc.stderr}\n'
                           f'{logs}')
    prefixes = [work / 'install' / p for p in PACKAGES]
    _prepend(env, 'AMENT_PREFIX_PATH', prefixes)
    _prepend(env, 'LD_LIBRARY_PATH', [p / 'lib' for p in prefixes])
    _prepend(env, 'PYTHONPATH', [next((p / 'lib').glob('python3*/site-packages'))
                                 for p in prefixes])
    return env
