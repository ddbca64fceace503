"""Install metadata in step: requirements.txt pins what setup.py and package.xml declare, and
the shipped parameter files hold exactly the nodes' declared defaults."""

import ast
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import yaml

from swingfree_core.parameter_specs import defaults_of
from swingfree_ros import crazyflie_bridge, planner_node, px4_bridge, sim_vehicle

ROOT = Path(__file__).resolve().parents[1]
# rosdep key of each runtime requirement; the ROS wheels stand for ROS packages.
ROSDEP = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'pyyaml': 'python3-yaml',
          'mcap': 'python3-mcap', 'mcap-ros2-support': 'python3-mcap-ros2-support',
          'lz4': 'python3-lz4', 'zstandard': 'python3-zstandard',
          'matplotlib': 'python3-matplotlib', 'tqdm': 'python3-tqdm',
          'mujoco': 'python3-mujoco', 'numba': 'python3-numba',
          'clarabel': 'python3-clarabel-pip', 'threadpoolctl': 'python3-threadpoolctl'}
ROS_WHEELS = {'ros-jazzy-rclpy': {'rclpy', 'rcl_interfaces', 'builtin_interfaces'},
              'ros-jazzy-common-interfaces': {'std_msgs', 'geometry_msgs', 'nav_msgs',
                                              'trajectory_msgs', 'sensor_msgs',
                                              'visualization_msgs', 'diagnostic_msgs'}}
# Imported only by the bridges, from the user's workspace: in package.xml, not in requirements.
BRIDGE_MESSAGES = {'px4_msgs', 'crazyflie_interfaces'}


def runtime_requirements() -> dict[str, str]:
    """name -> pinned version of the runtime section (before '# Tests and tooling')."""
    text = (ROOT / 'requirements.txt').read_text().split('# Tests and tooling')[0]
    out = {}
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            match = re.fullmatch(r'([A-Za-z0-9_.-]+)(\[[^\]]*\])?==(\S+)', line)
            assert match, f'requirements.txt: {line!r} is not pinned with =='
            out[match.group(1).lower()] = match.group(3)
    return out


def setup_install_requires() -> set[str]:
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == 'install_requires':
            return {ast.literal_eval(e).lower() for e in node.value.elts} - {'setuptools'}
    raise AssertionError('setup.py has no install_requires')


def test_every_requirement_is_pinned_and_setup_py_lists_the_runtime_ones():
    runtime = runtime_requirements()
    python_only = {name for name in runtime if name not in ROS_WHEELS}
    assert setup_install_requires() == python_only


def test_package_xml_declares_every_runtime_dependency():
    root = ET.parse(ROOT / 'package.xml').getroot()
    declared = {e.text for e in root.iter('exec_depend')}
    expected = set(BRIDGE_MESSAGES)
    for name in runtime_requirements():
        expected |= ROS_WHEELS.get(name) or {ROSDEP[name]}
    assert declared == expected
    assert root.findtext('version') == _setup_version()


def _setup_version() -> str:
    match = re.search(r"version='([^']+)'", (ROOT / 'setup.py').read_text())
    assert match
    return match.group(1)


def test_versions_agree():
    from swingfree_core import __version__
    assert __version__ == _setup_version()


def _declared_defaults(spec: dict) -> dict:
    return defaults_of(spec)


def test_planner_yaml_holds_the_declared_defaults():
    doc = yaml.safe_load((ROOT / 'params/planner.yaml').read_text())
    assert doc['swingfree_planner']['ros__parameters'] == \
        _declared_defaults(planner_node.PARAMETERS)


def test_sim_vehicle_yaml_holds_the_declared_defaults():
    doc = yaml.safe_load((ROOT / 'params/sim_vehicle.yaml').read_text())
    assert doc['swingfree_sim_vehicle']['ros__parameters'] == \
        _declared_defaults(sim_vehicle.PARAMETERS)


def _same(a, b) -> bool:
    """Equal, with NaN equal to NaN (a parameter whose NaN has a meaning)."""
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    return a == b


def test_bridge_yaml_files_hold_the_declared_defaults():
    for module, node, name in ((px4_bridge, 'swingfree_px4_bridge', 'px4_bridge'),
                               (crazyflie_bridge, 'swingfree_crazyflie_bridge',
                                'crazyflie_bridge')):
        doc = yaml.safe_load((ROOT / f'params/{name}.yaml').read_text())
        shipped = doc[node]['ros__parameters']
        declared = _declared_defaults(module.PARAMETERS)
        assert set(shipped) == set(declared), name
        assert all(_same(shipped[k], declared[k]) for k in declared), name
