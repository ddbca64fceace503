"""The ``mission`` executable against the simulated vehicle and the planner, three processes
over Fast DDS, started together as a user (or ``make demo``) starts them."""

import json
import subprocess

import pytest
import yaml
from ros_harness import BIN, NodeProcess

from swingfree_core.dynamics.estimation import MocapStateEstimator, StateUnavailable
from swingfree_core.errors import SwingfreeError
from swingfree_core.flight.geofence import check_finite
from swingfree_ros.mission import waiting_for_mocap

pytestmark = pytest.mark.serial


def _refusal(estimator: MocapStateEstimator, now: float) -> str:
    with pytest.raises(StateUnavailable) as caught:
        estimator.state(now, timeout=0.2)
    return str(caught.value)


def test_the_mission_retries_exactly_the_refusals_for_want_of_mocap():
    """The words the mission looks for are the estimator's own: none heard yet (either body)
    and stale. A refusal for anything in the request itself is not retried."""
    estimator = MocapStateEstimator()
    waiting = [_refusal(estimator, 0.0)]
    estimator.add_vehicle(0.0, (0.0, 0.0, 1.0), now=0.0)
    waiting.append(_refusal(estimator, 0.0))
    estimator.add_load(0.0, (0.0, 0.0, 0.0), now=0.0)
    waiting.append(_refusal(estimator, 5.0))
    assert [w.split(':')[0] for w in waiting] == ['no vehicle pose received yet',
                                                 'no load pose received yet', 'mocap is stale']
    assert all(waiting_for_mocap(w) for w in waiting)
    with pytest.raises(SwingfreeError) as caught:
        check_finite('goal', [float('nan'), 0.0, 1.0])
    for reason in (str(caught.value), "goal frame 'map' is not 'world'",
                   'goal [9.0, 0.0, 1.0] is outside the geofence', 'internal error: boom'):
        assert not waiting_for_mocap(reason), reason


def test_a_mission_started_with_the_nodes_flies_every_waypoint(tmp_path):
    """Started as ``make demo`` starts it, right after the nodes. The mission may hear the
    vehicle before the planner does (``make demo`` met that on this machine: every waypoint
    refused with "no vehicle pose received yet"); refusals for want of mocap are retried for 10 s
    (``mission.PLANNER_READY_TIMEOUT_S``). Whether this run meets the race is up to DDS
    discovery; what it checks is the whole mission, arrivals and exit status."""
    mission = tmp_path / 'mission.yaml'
    mission.write_text(yaml.safe_dump({'frame_id': 'world',
                                       'waypoints': [[0.0, -1.0, 1.2], [0.5, 0.0, 1.0]]}))
    sim = NodeProcess('sim_vehicle', '/m', {'physics': 'mujoco'}, tmp_path / 'sim.log')
    planner = NodeProcess('planner_node', '/m', {}, tmp_path / 'planner.log')
    try:
        run = subprocess.run([str(BIN / 'mission'), '--waypoints', str(mission), '--hold', '1',
                              '--json', '--ros-args', '-r', '__ns:=/m'],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, (run.stdout, run.stderr, planner.output())
        results = json.loads(run.stdout.strip().splitlines()[-1])
        assert [r['ok'] for r in results] == [True, True]
        assert all(r['final_distance_m'] < 0.1 for r in results)
    finally:
        sim.stop()
        assert planner.stop() == 0, planner.output()
