"""The message packages of the autopilots, for the bridge tests: the user's own when a sourced
workspace provides them, else the stand-ins of ``test/interfaces`` built with ``colcon build``.

The build (about 35 s of CMake here) is kept in ``build/test_interfaces/``, one directory per
content of ``test/interfaces`` and interpreter: `make test` builds it in its parallel part
(``test/test_interface_workspace.py``), and the bridge tests, which run alone, find it built.
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGES = ('px4_msgs', 'crazyflie_interfaces')
BIN = Path(sys.executable).parent
CACHE = HERE.parent / 'build' / 'test_interfaces'


def _prepend(env: dict, key: str, paths: list[Path]) -> None:
    old = env.get(key, '')
    env[key] = os.pathsep.join([str(p) for p in paths] + ([old] if old else []))


def _key() -> str:
    """What the build depends on: every file of the stand-ins, and the interpreter."""
    digest = hashlib.sha256(f'{sys.executable}\n{sys.version}\n'.encode())
    for path in sorted(p for p in (HERE / 'interfaces').rglob('*') if p.is_file()):
        digest.update(f'{path.relative_to(HERE)}\n'.encode() + path.read_bytes())
    return digest.hexdigest()[:16]


def message_environment() -> dict[str, str]:
    """Environment for processes that import both packages (built once per :func:`_key`)."""
    env = dict(os.environ)
    if all(importlib.util.find_spec(p) is not None for p in PACKAGES):
        return env
    CACHE.mkdir(parents=True, exist_ok=True)
    (CACHE / 'COLCON_IGNORE').touch()  # `colcon build` of the checkout must not find these
    work = CACHE / _key()
    with open(CACHE / 'lock', 'w') as lock:  # one build at a time, the others wait for it
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (work / 'built').is_file():
            shutil.rmtree(work, ignore_errors=True)
            _build(work, env)
            (work / 'built').touch()
    prefixes = [work / 'install' / p for p in PACKAGES]
    _prepend(env, 'AMENT_PREFIX_PATH', prefixes)
    _prepend(env, 'LD_LIBRARY_PATH', [p / 'lib' for p in prefixes])
    _prepend(env, 'PYTHONPATH', [next((p / 'lib').glob('python3*/site-packages'))
                                 for p in prefixes])
    return env


def _build(work: Path, env: dict[str, str]) -> None:
    """``colcon build`` of the stand-ins, sources copied to ``work/src``, installed in
    ``work/install``."""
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
