"""Full ``ros2msg`` schema text of a message type, as rosbag2 writes it into MCAP files.

The text is the type's own ``.msg`` file followed by every type it depends on, each after a
line of 80 ``=`` and ``MSG: pkg/Type``. The ``.msg`` files come from the ROS install's
``share/<pkg>/msg`` directories.
"""

from __future__ import annotations

import functools
from pathlib import Path

from swingfree_core.resources import share_dirs

__all__ = ['type_name', 'schema_text']

PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
              'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}
SEPARATOR = '=' * 80


def type_name(msg) -> str:
    """``pkg/msg/Type`` of a message instance or class."""
    cls = msg if isinstance(msg, type) else type(msg)
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def _share_dirs() -> list[Path]:
    return share_dirs() + [Path('/opt/ros/jazzy/share')]


def _msg_file(package: str, name: str) -> Path:
    for share in _share_dirs():
        path = share / package / 'msg' / f'{name}.msg'
        if path.is_file():
            return path
    raise FileNotFoundError(f'no definition of {package}/msg/{name} in {_share_dirs()}')


def _dependencies(text: str, package: str) -> list[tuple[str, str]]:
    deps = []
    for raw in text.splitlines():
        line = raw.split('#', 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) >= 2 and '=' in tokens[1]:
            continue  # a constant, e.g. "uint8 FOO=1"
        base = tokens[0].split('[')[0].split('<=')[0]
        if base in PRIMITIVES:
            continue
        if base == 'Header':
            deps.append(('std_msgs', 'Header'))
        elif '/' in base:
            parts = base.split('/')
            deps.append((parts[0], parts[-1]))
        else:
            deps.append((package, base))
    return deps


@functools.lru_cache(maxsize=None)
def schema_text(full_type: str) -> str:
    """The ros2msg schema of ``pkg/msg/Type`` with all its dependencies, depth first."""
    package, _, name = full_type.split('/')
    main = _msg_file(package, name).read_text()
    seen: set[tuple[str, str]] = set()
    parts: list[str] = []

    def visit(pkg: str, typ: str, text: str) -> None:
        for dep in _dependencies(text, pkg):
            if dep in seen:
                continue
            seen.add(dep)
            dep_text = _msg_file(*dep).read_text()
            parts.append(f'{SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{dep_text}')
            visit(dep[0], dep[1], dep_text)

    visit(package, name, main)
    return main + ''.join(f'\n{p}' for p in parts)
