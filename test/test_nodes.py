"""Planner and simulated vehicle as separate processes, over real rclpy and Fast DDS."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.qos import qos_profile_sensor_data
from ros_harness import STREAM_STALL_S, NodeProcess, Probe
from scheduling import fifo_permitted, fifo_threads

from swingfree_ros.runner import spin_until

pytestmark = pytest.mark.serial

HOME = (-1.0, -1.0, 1.0)


@pytest.fixture(scope='module')
def system(ros, tmp_path_factory):
    """Planner + simulated vehicle in namespace /t, as `ros2 run` would start them."""
    logs = tmp_path_factory.mktemp('t')
    sim = NodeProcess('sim_vehicle', '/t', {'initial_position': HOME}, logs / 'sim.log')
    planner = NodeProcess('planner_node', '/t', {'log_dir': str(logs)}, logs / 'planner.log')
    probe = Probe('/t')
    assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), planner.output()
    yield probe, planner, sim
    probe.destroy_node()
    sim.stop()
    assert planner.stop() == 0, planner.output()


def assert_stream_scheduling(planner: NodeProcess, stream: dict, priority: int) -> None:
    """The planner asked for ``priority`` (0: none): its stream's thread alone runs under
    SCHED_FIFO at it where the kernel permits, with the matching heartbeat and log line."""
    if priority and fifo_permitted(priority):
        assert fifo_threads(planner.proc.pid) == [priority]  # one thread: the stream's
        assert stream['priority'] == priority
        assert f'setpoint stream: SCHED_FIFO priority {priority}' in planner.output()
        return
    assert fifo_threads(planner.proc.pid) == [] and stream['priority'] == 0
    if priority:
        assert f'setpoint stream at normal priority: SCHED_FIFO priority {priority} ' \
            'refused' in planner.output()
    else:  # 0: the normal scheduler, and nothing said of it
        assert 'SCHED_FIFO' not in planner.output()


def test_by_default_the_setpoint_stream_alone_runs_under_sched_fifo_where_permitted(system):
    probe, planner, sim = system
    assert probe.spin_until(lambda: probe.last_status(heartbeat=True) is not None, 5.0)
    assert_stream_scheduling(planner, probe.last_status(heartbeat=True)['stream'], 50)
    assert fifo_threads(sim.proc.pid) == []  # a simulator asks for none by default


@pytest.mark.parametrize('priority', [0, 70])
def test_thread_priority_sets_the_streams_scheduling(ros, tmp_path, priority):
    sim = NodeProcess('sim_vehicle', '/rt', {'initial_position': HOME}, tmp_path / 'sim.log')
    planner = NodeProcess('planner_node', '/rt', {'thread_priority': priority},
                          tmp_path / 'planner.log')
    probe = Probe('/rt', poses=False)
    try:
        assert probe.spin_until(lambda: probe.last_status(heartbeat=True) is not None, 20.0), \
            planner.output()
        assert_stream_scheduling(planner, probe.last_status(heartbeat=True)['stream'], priority)
        assert probe.spin_until(lambda: len(probe.setpoints) > 25, 5.0)  # and it streams
        assert fifo_threads(sim.proc.pid) == []
    finally:
        probe.destroy_node()
        sim.stop()
        assert planner.stop() == 0, planner.output()


def positions(setpoints):
    return np.array([s[2] for s in setpoints])


def test_stream_holds_the_first_measured_pose(system):
    probe, _, _ = system
    np.testing.assert_allclose(probe.setpoints[-1][2], HOME, atol=1e-3)
    np.testing.assert_allclose(probe.setpoints[-1][3], 0.0)


def test_a_planned_flight_arrives_on_time_at_50_hz(system):
    probe, _, _ = system
    goal = (1.0, 1.0, 1.2)
    n0 = len(probe.setpoints)
    path = probe.plan(goal)
    assert len(path.poses) > 100
    end = path.poses[-1].pose.position
    assert math.dist((end.x, end.y, end.z), goal) <= 0.05
    stamps = np.array([p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec for p in path.poses])
    np.testing.assert_allclose(np.diff(stamps), 0.02, atol=1e-6)
    assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
    arrived = probe.last_status(state='arrived')
    flying = probe.last_status(state='flying', plan_id=arrived['plan_id'])
    assert 0.0 < flying['planning_ms'] < 1e3 and arrived['planning_ms'] == flying['planning_ms']
    # The flight lasts as long as the plan, whatever the ticks did: the arrival is told by
    # the first tick at or past the plan's end (its setpoint has the same stamp), however
    # late that tick came on a busy machine, and the tick before it was still short of it.
    end = flying['plan_start'] + arrived['plan_duration']
    assert probe.spin_until(
        lambda: any(s[1] >= arrived['stamp'] - 1e-5 for s in probe.setpoints), 5.0)
    before = max(s[1] for s in probe.setpoints if s[1] < arrived['stamp'] - 1e-5)
    assert before < end - 1e-5 and end <= arrived['stamp'] + 1e-5 < end + STREAM_STALL_S
    flight = [s for s in probe.setpoints[n0:] if 0 < s[5] < arrived['plan_duration']]
    offsets = np.array([s[1] - s[5] for s in flight])  # stamp - time_from_start = t0
    assert np.ptp(offsets) < 2e-3
    periods = np.diff([s[1] for s in probe.setpoints[n0:]])
    assert np.median(periods) == pytest.approx(0.02, abs=5e-4)
    # The spread of the periods is the machine's as much as the node's (docs/benchmarks.md
    # measures it beside a plain sleeping loop): here only that the stream keeps its rate
    # (the median above, the offsets' spread: no drift) and most ticks their time. Three
    # processes on 2 busy cores put 10.6% of the periods beyond 5 ms once; with a spinning
    # process beside them as well, 27.7%.
    assert np.mean(np.abs(periods - 0.02) < 0.005) > 0.5 and periods.max() < STREAM_STALL_S
    # The simulated vehicle really got there.
    assert probe.spin_until(lambda: math.dist(probe.vehicle[-1][1], goal) < 0.05, 5.0)


def held_setpoint(probe) -> np.ndarray:
    """The setpoint the vehicle holds: once the flight before has arrived, the latest one,
    after one stamped later than the arrival has come (status and setpoints are separate
    topics); the first hover where no flight came before."""
    probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
    arrived = probe.last_status(state='arrived')
    if arrived is not None:
        probe.setpoint_after(arrived)
    return probe.setpoints[-1][2]


def test_a_start_pose_plans_without_flying(system):
    probe, _, _ = system
    before = held_setpoint(probe)
    flights = len(probe.events('flying'))
    start = (-1.5, 1.5, 0.8)
    path = probe.plan((0.0, 0.0, 1.0), start=start)
    first = path.poses[0].pose.position
    assert (first.x, first.y, first.z) == start and len(path.poses) > 50
    probe.spin_for(0.3)
    assert len(probe.events('flying')) == flights
    # Not flown: the setpoint stays at the goal it held and does not head for the requested
    # start, 2.6 m away. The closed loop damps the swing left there by moving it a little:
    # by millimetres on a machine that kept up, by 2.6 cm once after a flight slowed down by
    # a spinning process beside it.
    held = probe.setpoints[-1][2]
    assert math.dist(held, before) < 0.1, (held, before)
    assert math.dist(held, start) > math.dist(before, start) - 0.1, (held, before)


BAD_REQUESTS = {
    'nan_goal': (dict(goal=(math.nan, 0.0, 1.0)), 'goal contains NaN or inf'),
    'inf_goal': (dict(goal=(0.0, math.inf, 1.0)), 'goal contains NaN or inf'),
    'wrong_frame': (dict(goal=(0.0, 0.0, 1.0), frame='map'), "goal frame 'map' is not 'world'"),
    'empty_frame': (dict(goal=(0.0, 0.0, 1.0), frame=''), "goal frame '' is not 'world'"),
    'start_frame': (dict(goal=(0.0, 0.0, 1.0), start=(0, 0, 1), start_frame='odom'),
                    "start frame 'odom'"),
    'outside_fence': (dict(goal=(0.0, 5.0, 1.0)), 'outside the geofence'),
    'below_ground': (dict(goal=(0.0, 0.0, -0.5)), 'outside the geofence'),
    'load_in_floor': (dict(goal=(0.5, 0.5, 0.3)), 'the load would hang at [0.5, 0.5, -0.32]'),
    'nan_tolerance': (dict(goal=(0.0, 0.0, 1.0), tolerance=math.nan), 'tolerance must be'),
}


@pytest.mark.parametrize('case', sorted(BAD_REQUESTS))
def test_bad_requests_get_an_empty_plan_and_change_nothing(system, case):
    probe, planner, _ = system
    kwargs, reason = BAD_REQUESTS[case]
    before = held_setpoint(probe)
    n = len(probe.setpoints)
    path = probe.request(**kwargs)
    assert len(path.poses) == 0
    assert probe.spin_until(lambda: any(reason in s['reason'] for s in probe.statuses[-5:]
                                        if s.get('refused')), 5.0)
    assert probe.spin_until(lambda: len(probe.setpoints) > n + 10, 5.0)  # stream goes on
    # Not flown: the setpoint stays at the goal it held (the closed loop damps the swing
    # left there by millimetres; it does not head for the requested start).
    np.testing.assert_allclose(probe.setpoints[-1][2], before, atol=0.02)
    assert planner.alive()


def test_preemption_keeps_the_stream_continuous(system):
    probe, _, _ = system
    probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
    n0 = len(probe.setpoints)
    probe.plan((-1.0, 1.0, 1.5))
    first = probe.statuses[-1]['plan_id'] if probe.statuses else 0
    probe.spin_for(1.5)
    probe.plan((1.0, -1.0, 0.8))
    assert probe.spin_until(lambda: probe.last_status(state='aborted') is not None, 5.0)
    aborted = probe.last_status(state='aborted')
    assert 'preempted' in aborted['reason'] and aborted['plan_id'] >= first
    assert probe.spin_until(
        lambda: (s := probe.last_status(state='arrived')) is not None
        and s['plan_id'] == aborted['plan_id'] + 1, 20.0)
    sp = sorted(probe.setpoints[n0:], key=lambda s: s[1])
    pos = positions(sp)
    vel = np.array([s[3] for s in sp])
    dt = np.diff([s[1] for s in sp])
    # No jump anywhere, at the start from hover or at the preemption: between two setpoints
    # the position moves no more than the speed allows and the velocity no more than the
    # largest acceleration (3 m/s^2 per axis) allows; the small slack covers the estimated
    # velocity a plan from hover starts with.
    speed = np.linalg.norm(vel, axis=1).max()
    assert np.max(np.linalg.norm(np.diff(pos, axis=0), axis=1) - speed * dt) < 0.01
    a_max = 3.0 * math.sqrt(3.0)
    assert np.all(np.linalg.norm(np.diff(vel, axis=0), axis=1) <= a_max * dt + 0.03)


def test_without_mocap_no_plan_is_flown_and_no_stream_starts(ros, tmp_path):
    planner = NodeProcess('planner_node', '/lonely', {'max_duration': 2.0},
                          tmp_path / 'planner.log')
    probe = Probe('/lonely')
    fake = probe.create_publisher(PoseStamped, 'vehicle/pose', qos_profile_sensor_data)
    try:
        # Poses in the wrong frame, or with NaN, are not mocap: they start nothing.
        assert probe.spin_until(lambda: fake.get_subscription_count() > 0, 15.0)

        def publish_bad_poses():
            for frame, x in (('map', 0.0), ('world', math.nan)):
                msg = PoseStamped()
                msg.header.frame_id = frame
                msg.header.stamp = probe.get_clock().now().to_msg()
                msg.pose.position.x = x
                fake.publish(msg)
            return "frame 'map'" in planner.output()  # best effort: until one got through

        assert probe.spin_until(publish_bad_poses, 10.0)
        for _ in range(20):
            publish_bad_poses()
            probe.spin_for(0.01)
        assert len(probe.request((0.0, 0.0, 1.0)).poses) == 0
        assert probe.spin_until(lambda: any('no vehicle pose received yet' in s['reason']
                                            for s in probe.statuses), 5.0)
        long_way = probe.request((1.9, 1.9, 2.0), start=(-1.9, -1.9, 0.2))
        assert len(long_way.poses) == 0
        assert probe.spin_until(lambda: any('cannot arrive within max_duration 2 s'
                                            in s['reason'] for s in probe.statuses), 5.0)
        assert probe.setpoints == [] and planner.alive()
    finally:
        probe.destroy_node()
        planner.stop()


def test_stale_mocap_is_refused_while_the_stream_goes_on(ros, tmp_path):
    sim = NodeProcess('sim_vehicle', '/stale', {}, tmp_path / 'sim.log')
    planner = NodeProcess('planner_node', '/stale', {}, tmp_path / 'planner.log')
    probe = Probe('/stale')
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0)
        # /diagnostics: the mocap is fresh, every component of the planner reports.
        assert probe.spin_until(lambda: probe.diagnostic('mocap', level=0), 5.0), \
            probe.diagnostics[-5:]
        assert {d['component'] for d in probe.diagnostics} == {
            'setpoint stream', 'mocap', 'swing filter', 'flight log', 'flight'}
        assert all(d['hardware_id'] == 'stale' for d in probe.diagnostics)
        sim.stop()
        m = len(probe.setpoints)  # 0.3 s of spinning takes the poses still on their way
        assert probe.spin_until(lambda: len(probe.setpoints) > m + 15, 5.0)
        n, m = len(probe.vehicle), len(probe.setpoints)
        assert probe.spin_until(lambda: len(probe.setpoints) > m + 10, 5.0)
        assert len(probe.vehicle) <= n + 1  # the mocap really is gone
        assert len(probe.request((0.0, 0.0, 1.0)).poses) == 0
        assert probe.spin_until(lambda: any('mocap is stale' in s['reason']
                                            for s in probe.statuses), 5.0)
        stale = probe.spin_until(lambda: probe.diagnostic('mocap', level=1, contains='stale'),
                                 5.0)
        assert stale, probe.diagnostics[-5:]
        assert float(probe.diagnostic('mocap')['values']['age_s']) > 0.5
        n = len(probe.setpoints)
        assert probe.spin_until(lambda: len(probe.setpoints) > n + 10, 5.0)
    finally:
        probe.destroy_node()
        sim.stop()  # stopped in the test; here too where the test failed before
        planner.stop()


def test_two_namespaced_planners_do_not_interfere(ros, tmp_path):
    starts = {'/quad1': (-1.0, -1.0, 1.0), '/quad2': (1.0, 1.0, 1.5)}
    goals = {'/quad1': (1.0, -1.0, 1.0), '/quad2': (-1.0, 1.0, 0.8)}
    procs, probes = [], {}
    try:
        for ns, start in starts.items():
            procs.append(NodeProcess('sim_vehicle', ns, {'initial_position': start,
                                                         'mocap_rate_hz': 50.0},
                                     tmp_path / f'{ns[1:]}_sim.log'))
            procs.append(NodeProcess('planner_node', ns, {}, tmp_path / f'{ns[1:]}_pl.log'))
            # Four nodes on 2 cores: mocap at 50 Hz (at 100 Hz the simulators missed 10-30%
            # of their ticks), the test process reads the poses only at the end, and each
            # pair starts once the one before streams (start-up is the busiest time).
            probe = probes[ns] = Probe(ns, poses=False)
            assert probe.spin_until(lambda p=probe: len(p.setpoints) > 5, 20.0)
            np.testing.assert_allclose(probe.setpoints[-1][2], start, atol=1e-3)
        for ns, probe in probes.items():
            # Four node processes on 2 cores: a planner can stall for ~0.3 s and refuse a
            # request as 'mocap is stale' (docs/benchmarks.md, soak); plan() asks again then.
            probe.plan(goals[ns])
        # Four node processes on 2 cores: a 6 s flight can take much longer under load.
        assert spin_until(list(probes.values()), lambda: all(
            p.last_status(state='arrived') for p in probes.values()), 40.0), \
            {ns: (p.statuses[-3:], p.events('aborted')) for ns, p in probes.items()}
        for ns, probe in probes.items():  # each planner's own diagnostics, by namespace
            assert {(d['node'], d['hardware_id']) for d in probe.diagnostics} == {
                ('swingfree_planner', ns[1:])}
            assert probe.diagnostic('flight')['values']['state'] in ('flying', 'arrived')
        for probe in probes.values():
            probe.watch_poses(load=False)
        for ns, probe in probes.items():
            # The status and the setpoint of the arrival tick travel on different topics.
            assert probe.spin_until(
                lambda p=probe, g=goals[ns]: math.dist(p.setpoints[-1][2], g) < 0.06, 15.0), \
                (ns, probe.setpoints[-1][2], probe.statuses[-3:],
                 [proc.output()[-2000:] for proc in procs])
            # The vehicle follows its setpoints with a lag (longer on a loaded machine), and
            # holds the goal after arrival.
            assert probe.spin_until(lambda p=probe, g=goals[ns]: bool(p.vehicle) and math.dist(
                p.vehicle[-1][1], g) < 0.1, 5.0)
            assert len(probe.events('flying')) == 1
    finally:
        for probe in probes.values():
            probe.destroy_node()
        for proc in procs:
            proc.stop()


def test_a_bad_psi_file_stops_the_node_with_one_line(ros, tmp_path):
    bad = tmp_path / 'psi.yaml'
    bad.write_text('psi: {mean: [-1, -2, 0.5, -4]}\n')
    proc = NodeProcess('planner_node', '/bad', {'psi_file': str(bad)}, tmp_path / 'out.log')
    proc.proc.wait(30)
    assert proc.proc.returncode == 2
    lines = [line for line in proc.output().splitlines() if line.strip()]
    assert lines == [f'planner_node: error: {bad}: psi.mean: psi[2] = 0.5 >= 0; every '
                     'component must be negative (Proposition A.1), otherwise the value '
                     'function has no maximum at the goal']


def _core_steps(value_file, start, goal, planning_model='paper', **planner_args) -> int:
    """Steps of the plan the core planner makes (on its own planning model, as a node does)."""
    from swingfree_core.dynamics.planning_models import make_planning_model
    from swingfree_core.planning.greedy import GreedyPlanner
    from swingfree_core.planning.psi_file import load_psi_file
    from swingfree_core.planning.rollout import rollout
    from swingfree_core.resources import params_dir
    model = make_planning_model(planning_model)
    planner = GreedyPlanner(load_psi_file(params_dir() / value_file), model=model,
                            **planner_args)
    state = np.zeros((1, 10))
    state[0, :3] = np.subtract(start, goal)
    return int(rollout(planner, model, state).steps[0])


def test_the_default_is_the_paper_planner_and_the_coupled_one_a_params_file_away(system, ros,
                                                                                 tmp_path):
    probe, _, _ = system
    start, goal = (-1.5, 1.5, 0.8), (0.5, -0.5, 1.2)
    probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
    paper = probe.plan(goal, start=start)
    assert abs(len(paper.poses) - 1 - _core_steps('psi_3d.yaml', start, goal)) <= 2
    import yaml

    from swingfree_core.resources import params_dir
    preset = yaml.safe_load((params_dir() / 'planner_coupled.yaml').read_text())
    sim = NodeProcess('sim_vehicle', '/p', {'initial_position': HOME}, tmp_path / 'sim.log')
    coupled_node = NodeProcess('planner_node', '/p',
                               preset['swingfree_planner']['ros__parameters'],
                               tmp_path / 'planner.log')
    other = Probe('/p')
    try:
        assert other.spin_until(lambda: len(other.setpoints) > 5, 20.0), coupled_node.output()
        coupled = other.plan(goal, start=start)
        params = preset['swingfree_planner']['ros__parameters']
        expected = _core_steps('psi_coupled.yaml', start, goal,
                               max_swing_deg=params['max_swing_deg'],
                               goal_horizon_m=params['goal_horizon'],
                               settle_s=params['settle_s'])
        assert abs(len(coupled.poses) - 1 - expected) <= 2
        assert len(paper.poses) > len(coupled.poses) + 25, 'the coupled plan is faster'
    finally:
        other.destroy_node()
        sim.stop()
        assert coupled_node.stop() == 0, coupled_node.output()


def test_planning_model_pendulum_plans_a_descent_with_the_pendulums_physics(ros, tmp_path):
    """Descending 1.4 m under a 10 deg budget: the pendulum's equations (accelerating down
    softens the pendulum) take 234 steps where the paper's take 216 (core figures)."""
    start, goal = (-1.8, -1.8, 2.3), (1.5, 1.5, 0.9)
    params = {'psi_file': 'psi_coupled.yaml', 'max_swing_deg': 10.0, 'settle_s': 1.2}
    sim = NodeProcess('sim_vehicle', '/pm', {'initial_position': HOME}, tmp_path / 'sim.log')
    node = NodeProcess('planner_node', '/pm', {**params, 'planning_model': 'pendulum'},
                       tmp_path / 'planner.log')
    probe = Probe('/pm')
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), node.output()
        steps = len(probe.plan(goal, start=start).poses) - 1
    finally:
        probe.destroy_node()
        sim.stop()
        assert node.stop() == 0, node.output()
    pendulum = _core_steps('psi_coupled.yaml', start, goal, 'pendulum', max_swing_deg=10.0,
                           settle_s=1.2)
    paper = _core_steps('psi_coupled.yaml', start, goal, max_swing_deg=10.0, settle_s=1.2)
    assert abs(steps - pendulum) <= 2 and pendulum > paper + 10, (steps, pendulum, paper)


def test_the_min_time_preset_plans_the_minimum_time_trajectory_and_flies_it(ros, tmp_path):
    """With the shipped ``planner_min_time.yaml`` the node's plan is the core's minimum-time
    plan (fewer steps than the coupled preset's from the same start), and flown in closed
    loop it arrives."""
    import yaml

    from swingfree_core.resources import params_dir
    start, goal = (-1.5, 1.5, 0.8), (0.5, -0.5, 1.2)
    preset = yaml.safe_load((params_dir() / 'planner_min_time.yaml').read_text())
    params = preset['swingfree_planner']['ros__parameters']
    assert params['min_time_s'] == 12.0 and params['replan_lead'] == 0.3
    sim = NodeProcess('sim_vehicle', '/mt', {'initial_position': HOME}, tmp_path / 'sim.log')
    node = NodeProcess('planner_node', '/mt', params, tmp_path / 'planner.log')
    probe = Probe('/mt')
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), node.output()
        steps = len(probe.plan(goal, start=start).poses) - 1
        probe.plan(goal)  # from where the vehicle is, flown
        assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 30.0), \
            node.output()
    finally:
        probe.destroy_node()
        sim.stop()
        assert node.stop() == 0, node.output()
    fast = _core_steps('psi_coupled.yaml', start, goal, max_swing_deg=10.0, settle_s=1.2,
                       min_time_s=12.0)
    preset = _core_steps('psi_coupled.yaml', start, goal, max_swing_deg=10.0, settle_s=1.2)
    assert abs(steps - fast) <= 2 and fast < preset - 10, (steps, fast, preset)


@pytest.mark.parametrize('params, message', [
    ({'max_swing_deg': -1.0}, "parameter 'max_swing_deg' = -1 is out of range"),
    ({'min_time_s': 12.5}, "parameter 'min_time_s' = 12.5 is out of range"),
    ({'min_time_s': 6.0}, 'min_time_s needs a terminal settle'),
    ({'goal_horizon': 'far'}, "parameter 'goal_horizon'"),
    ({'settle_s': 9.0}, "parameter 'settle_s' = 9 is out of range"),
    ({'planning_model': 'rk4'}, "parameter 'planning_model'"),
    ({'psi_file': 'psi_none.yaml'}, 'psi_none.yaml: psi file not found'),
])
def test_a_bad_budget_horizon_or_preset_stops_the_node_with_one_line(ros, tmp_path, params,
                                                                     message):
    proc = NodeProcess('planner_node', '/badp', params, tmp_path / 'out.log')
    proc.proc.wait(30)
    assert proc.proc.returncode == 2
    lines = [line for line in proc.output().splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0], lines
