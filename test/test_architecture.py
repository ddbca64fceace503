"""The layers of swingfree_core and what may import what (docs/architecture.md).

Every import, at module level or inside a function, is read from the source with ``ast``:
imports run down the layers only, no two modules import each other (the module graph has no
cycle), the core imports no ROS, and the real-time node does not load the MCAP libraries.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / 'swingfree_core'

# Layer of each part of the core (the shared root modules first: errors and defaults, then the
# helpers on them); a module may import only from parts of a lower layer or
# from its own part. `logs` and `dynamics` are independent of each other.
LAYERS = {'errors': 0, 'defaults': 0, 'resources': 0.5, 'parameter_specs': 0.5, 'yaml_io': 0.5,
          '__init__': 0,
          'logs': 1, 'dynamics': 1, 'bridges': 1, 'planning': 2, 'plants': 2, 'flight': 3,
          'evaluation': 4,
          'cli_args': 0.5, 'cli_plan': 4.5, 'cli': 5, '__main__': 6}
INDEPENDENT = {('logs', 'dynamics'), ('dynamics', 'logs')}


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix('')
    parts = list(rel.parts)
    if parts[-1] == '__init__':
        parts = parts[:-1] if len(parts) > 1 else parts
    return '.'.join(parts)


def part_of(module: str) -> str:
    parts = module.split('.')
    return parts[1] if len(parts) > 1 else '__init__'


def imports_of(path: Path) -> set[str]:
    """Absolute names of every module that ``path`` imports."""
    tree = ast.parse(path.read_text())
    package = module_name(path).split('.')
    if path.name != '__init__.py':
        package = package[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ''
            out.add(target)
            # `from . import plots` imports a module, not a name
            for alias in node.names:
                candidate = f'{target}.{alias.name}'
                if (ROOT / candidate.replace('.', '/')).with_suffix('.py').exists() or \
                        (ROOT / candidate.replace('.', '/')).is_dir():
                    out.add(candidate)
    return out


CORE_FILES = sorted(CORE.rglob('*.py'))


def test_every_core_part_has_a_layer():
    parts = {part_of(module_name(p)) for p in CORE_FILES}
    assert parts <= set(LAYERS), f'parts without a layer: {parts - set(LAYERS)}'


@pytest.mark.parametrize('path', CORE_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_core_imports_run_down_the_layers(path):
    me = part_of(module_name(path))
    for target in imports_of(path):
        root = target.split('.')[0]
        assert root != 'rclpy' and not root.endswith('_msgs') and root != 'swingfree_ros', \
            f'{path.name} imports {target}: the core knows no ROS'
        if root != 'swingfree_core' or target == 'swingfree_core':
            continue
        other = part_of(target)
        if other == me:
            continue
        assert (me, other) not in INDEPENDENT, f'{path.name} ({me}) imports {target} ({other})'
        assert LAYERS[other] < LAYERS[me], \
            f'{path.relative_to(ROOT)} ({me}, layer {LAYERS[me]}) imports {target} ' \
            f'({other}, layer {LAYERS[other]}): imports must run down the layers'


def test_no_two_modules_import_each_other():
    files = CORE_FILES + sorted((ROOT / 'swingfree_ros').glob('*.py'))
    graph = {module_name(p): {m for m in imports_of(p) if m.startswith('swingfree_')}
             for p in files}
    graph = {k: {m for m in v if m in graph and m != k} for k, v in graph.items()}
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycle = trail[trail.index(nxt):] + [nxt]
                pytest.fail(f'import cycle: {" -> ".join(cycle)}')
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = 2

    for node in graph:
        if node not in state:
            visit(node, [node])


def test_modules_stay_small():
    for path in CORE_FILES + sorted((ROOT / 'swingfree_ros').glob('*.py')):
        lines = len(path.read_text().splitlines())
        assert lines <= 400, f'{path.relative_to(ROOT)} has {lines} lines'


def test_the_planner_node_does_not_load_the_log_reader():
    """The real-time node decodes poses with the small CDR module, not the MCAP reader."""
    code = ('import sys, swingfree_ros.planner_node; '
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('mcap', 'mcap_ros2', 'lz4', 'zstandard') or m.startswith('swingfree_core.logs.r')))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    loaded = eval(out.stdout.strip())
    # The flight recorder writes with mcap's writer (which brings lz4 and zstd); the reader
    # and its decoders stay out.
    assert not [m for m in loaded if m.startswith(('swingfree_core.logs.reader',
                                                   'swingfree_core.logs.recover',
                                                   'swingfree_core.logs.records',
                                                   'mcap_ros2'))], loaded
