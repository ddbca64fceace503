"""Parameter specs: kinds, ranges, integers for floats, unknown names; and what they bound."""

import math

import numpy as np
import pytest

from swingfree_core.errors import ConfigError, SwingfreeError
from swingfree_core.flight.geofence import Geofence, PlanningError
from swingfree_core.flight.node_parameters import PLANNER_PARAMETERS, SIM_VEHICLE_PARAMETERS
from swingfree_core.flight.plan import plan_flight
from swingfree_core.parameter_specs import defaults_of, unknown_names, validate
from swingfree_core.planning.arrival import ArrivalRule
from swingfree_core.planning.greedy import GreedyPlanner
from swingfree_core.planning.value import PsiFileError, ValueFunction

PSI = (-107700.0, -1660.0, -329600.0, -1230.0)


@pytest.mark.parametrize('spec', [PLANNER_PARAMETERS, SIM_VEHICLE_PARAMETERS])
def test_the_defaults_are_valid(spec):
    assert validate(spec, {}) == defaults_of(spec)


@pytest.mark.parametrize('name, value, message', [
    ('rate_hz', -5.0, r"'rate_hz' = -5 is out of range: it must be from 1 to 500"),
    ('rate_hz', 0, r"'rate_hz' = 0 is out of range"),
    ('rate_hz', 1e9, r'from 1 to 500'),
    ('rate_hz', math.nan, r"'rate_hz' = nan is out of range"),
    ('max_duration', 1e12, r"'max_duration' = 1e\+12 is out of range: it must be from 0.1 "),
    ('max_duration', math.inf, r'out of range'),
    ('replan_lead', -1.0, r"'replan_lead' = -1 is out of range: it must be from 0.02 to 5"),
    ('mocap_timeout', 0.0, r'mocap_timeout'),
    ('cable_length', 'long', r"'cable_length' must be a number, got 'long'"),
    ('cable_length', True, r'must be a number'),
    ('geofence_min', [0.0, 0.0], r"'geofence_min' must be a list of 3 numbers"),
    ('geofence_max', [1.0, math.inf, 1.0], r'each component must be'),
    ('frame_id', 3, r"'frame_id' must be a string"),
    ('psi_trial', -1, r"'psi_trial' must be 'mean' or a trial index"),
    ('psi_trial', 'last', r"'psi_trial' must be 'mean' or a trial index"),
    ('thread_priority', 100, r"'thread_priority' = 100 is out of range: it must be from 0 to 99"),
    ('thread_priority', -1, r"'thread_priority' = -1 is out of range"),
    ('thread_priority', 2.5, r"'thread_priority' must be an integer"),
])
def test_a_bad_value_names_the_parameter_and_its_range(name, value, message):
    with pytest.raises(ConfigError, match=message):
        validate(PLANNER_PARAMETERS, {name: value})


def test_integers_are_accepted_where_a_float_is_expected():
    values = validate(PLANNER_PARAMETERS, {'cable_length': 1, 'rate_hz': 100,
                                           'geofence_min': [-2, -2, 0], 'psi_trial': '3'})
    assert values['cable_length'] == 1.0 and isinstance(values['cable_length'], float)
    assert values['geofence_min'] == [-2.0, -2.0, 0.0] and values['psi_trial'] == 3
    with pytest.raises(ConfigError, match="'seed' must be an integer"):
        validate(SIM_VEHICLE_PARAMETERS, {'seed': 1.5})


@pytest.mark.parametrize('typo, closest', [('cable_lenght', 'cable_length'),
                                           ('ratehz', 'rate_hz'),
                                           ('geofence_mn', 'geofence_min'),
                                           ('log_dri', 'log_dir')])
def test_a_misspelt_name_is_refused_with_the_closest_valid_one(typo, closest):
    problem = unknown_names(PLANNER_PARAMETERS, ['rate_hz', typo])
    assert problem == f"unknown parameter '{typo}'; did you mean '{closest}'?"


def test_unknown_names_far_from_any_list_the_known_ones_and_use_sim_time_is_known():
    assert 'known parameters: action_step' in unknown_names(PLANNER_PARAMETERS, ['zzzz'])
    assert unknown_names(PLANNER_PARAMETERS, ['use_sim_time', 'log_dir']) is None


@pytest.mark.parametrize('psi', [(-1e-300, -1.0, -1.0, -1.0), (-1.0, -1e300, -1.0, -1.0)])
def test_a_psi_of_absurd_magnitude_is_refused(psi):
    with pytest.raises(PsiFileError, match=r'each \|psi_i\| must be from 1e-09 to 1e\+15'):
        ValueFunction(psi)


def test_every_error_of_the_project_is_a_swingfree_error():
    for cls in (ConfigError, PsiFileError, PlanningError):
        assert issubclass(cls, SwingfreeError)


PLANNER = GreedyPlanner(ValueFunction(PSI))
FENCE = Geofence((-2.0, -2.0, 0.0), (2.0, 2.0, 2.5))


def start_at(p):
    s = np.zeros(10)
    s[:3] = p
    return s


@pytest.mark.parametrize('goal_z', [0.05, 0.3, 0.6, 0.61])
def test_a_goal_whose_load_would_hang_below_the_fence_is_refused(goal_z):
    with pytest.raises(PlanningError, match=r'the load would hang at .* outside the geofence'):
        plan_flight(PLANNER, start_at((-1.0, -1.0, 1.0)), (1.0, 1.0, goal_z), 15.0,
                    ArrivalRule(), FENCE)


def test_a_load_path_that_dips_out_of_the_fence_is_refused_though_the_vehicle_stays_in():
    """Descending at 2 m/s towards a goal 0.63 m up: the vehicle stays above the floor, but
    braking swings the load 8 cm below it. The fence holds the load too."""
    start = start_at((-1.0, -1.0, 1.2))
    start[5] = -2.0
    goal = (0.0, 0.0, 0.63)
    roomy = Geofence((-3.0, -3.0, -5.0), (3.0, 3.0, 3.0))
    plan = plan_flight(PLANNER, start, goal, 15.0, ArrivalRule(), roomy)
    assert plan.states[:, 2].min() > 0.5 and plan.load_positions(0.62)[:, 2].min() < -0.05
    with pytest.raises(PlanningError, match=r'the planned load path leaves the geofence at '
                                            r't=\d+\.\d\d s'):
        plan_flight(PLANNER, start, goal, 15.0, ArrivalRule(), FENCE)


def test_goals_that_keep_the_load_inside_still_plan():
    for goal in [(1.0, 1.0, 0.7), (-1.0, 1.0, 1.6), (0.0, 0.0, 2.5)]:
        plan = plan_flight(PLANNER, start_at((-1.0, -1.0, 1.0)), goal, 15.0, ArrivalRule(),
                           FENCE)
        assert np.all(FENCE.contains(plan.load_positions(0.62)))
