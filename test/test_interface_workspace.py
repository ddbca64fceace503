"""The autopilots' message packages that the bridge tests fly against: built (or found in the
user's sourced workspace) and importable with what the bridges use. Built here, in the
parallel part of `make test`, so that the bridge tests, which run alone, find them built."""

import importlib.util
import subprocess
import sys

import pytest
from interface_workspace import CACHE, PACKAGES, _key, message_environment

USED = ('from px4_msgs.msg import OffboardControlMode, TrajectorySetpoint\n'
        'from crazyflie_interfaces.msg import FullState\n'
        'from crazyflie_interfaces.srv import NotifySetpointsStop\n'
        'print(TrajectorySetpoint().position, FullState().pose.position.x)\n')


def test_the_message_packages_build_and_import():
    env = message_environment()
    out = subprocess.run([sys.executable, '-c', USED], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['[0.', '0.', '0.]', '0.0'], out.stdout


def test_a_second_call_finds_the_build_and_does_not_build_again():
    env = message_environment()
    if all(importlib.util.find_spec(p) is not None for p in PACKAGES):
        pytest.skip("the user's sourced workspace provides the packages: nothing is built")
    work = CACHE / _key()
    assert str(work / 'install') in env['PYTHONPATH']
    built = (work / 'built').stat().st_mtime_ns
    assert message_environment() == env
    assert (work / 'built').stat().st_mtime_ns == built
