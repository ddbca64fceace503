"""`colcon build` of the checkout lays out a ROS package that `ros2 run` can start."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent


@pytest.fixture(scope='module')
def install(tmp_path_factory, repo):
    work = tmp_path_factory.mktemp('colcon')
    proc = subprocess.run(
        [str(BIN / 'colcon'), 'build', '--base-paths', str(repo), '--build-base',
         str(work / 'build'), '--install-base', str(work / 'install')],
        cwd=work, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return work / 'install'


def test_executables_land_where_ros2_run_looks(install):
    lib = install / 'swingfree_ros' / 'lib' / 'swingfree_ros'
    for exe in ('planner_node', 'sim_vehicle', 'mission', 'swingfree', 'px4_bridge',
                'crazyflie_bridge'):
        assert os.access(lib / exe, os.X_OK), exe
    share = install / 'swingfree_ros' / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'swingfree_ros').is_file()
    for name in ('psi_3d.yaml', 'psi_2d.yaml', 'psi_coupled.yaml', 'planner.yaml',
                 'planner_coupled.yaml', 'planner_min_time.yaml', 'mission_9.yaml',
                 'px4_bridge.yaml', 'crazyflie_bridge.yaml'):
        assert (share / 'swingfree_ros' / 'params' / name).is_file()
    assert (share / 'swingfree_ros' / 'package.xml').is_file()


def test_installed_executables_run(install, tmp_path):
    prefix = install / 'swingfree_ros'
    lib = prefix / 'lib' / 'swingfree_ros'
    site = next((prefix / 'lib').glob('python3*/site-packages'))
    env = dict(os.environ, PYTHONPATH=str(site), AMENT_PREFIX_PATH=str(prefix))
    out = subprocess.run([sys.executable, str(lib / 'swingfree'), '--version'], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith('swingfree ')
    log = tmp_path / 'planner.log'
    with open(log, 'w') as fh:
        node = subprocess.Popen([sys.executable, str(lib / 'planner_node'), '--ros-args', '-r',
                                 '__ns:=/colcon'], env=env, stdout=fh, stderr=subprocess.STDOUT)
        # The installed copy compiles the planner's solvers itself on its first start (its
        # own cache: numba keys it by the source file), about 20 s here.
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and 'planning with' not in log.read_text():
            assert node.poll() is None, log.read_text()
            time.sleep(0.1)
        node.send_signal(signal.SIGINT)
        assert node.wait(10) == 0
    text = log.read_text()
    # The installed node found the installed psi, not the source tree's.
    assert f'{prefix}/share/swingfree_ros/params/psi_3d.yaml' in text, text
