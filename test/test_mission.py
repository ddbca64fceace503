"""The ``mission`` executable against the simulated vehicle and the planner, three processes
over Fast DDS, started together as a user (or ``make demo``) starts them."""

import json
import subprocess

import yaml
from ros_harness import BIN, NodeProcess


def test_a_mission_started_with_the_nodes_flies_every_waypoint(tmp_path):
    """Started as ``make demo`` starts it, right after the nodes. The mission may hear the
    vehicle before the planner does (``make demo`` met that on this machine: every waypoint
    refused with "no vehicle pose received yet"); that refusal is retried for up to 10 s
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
