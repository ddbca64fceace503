"""The planner's markers: what they draw from the poses, setpoint and plan (no DDS)."""

import math

import numpy as np
from visualization_msgs.msg import Marker

from swingfree_ros.flight_view import PATH_POINTS, FlightView


def test_nothing_is_drawn_before_vehicle_and_load_are_seen():
    view = FlightView('world')
    assert view.markers(1.0) is None
    view.vehicle = np.array([0.0, 0.0, 1.0])
    assert view.markers(1.0) is None


def test_cable_colour_follows_the_swing_and_the_text_says_it():
    view = FlightView('map')
    view.vehicle = (0.5, -0.5, 2.0)  # mocap hands over tuples too
    colours = {}
    for deg in (2.0, 10.0, 30.0):
        a = math.radians(deg)
        view.load = np.array([0.5 + 0.62 * math.sin(a), -0.5, 2.0 - 0.62 * math.cos(a)])
        by_id = {m.id: m for m in view.markers(3.0).markers}
        assert set(by_id) == {0, 1, 2, 5}  # no setpoint or plan yet
        cable = by_id[1]
        assert cable.type == Marker.LINE_LIST and cable.header.frame_id == 'map'
        assert [(p.x, p.y, p.z) for p in cable.points] == [(0.5, -0.5, 2.0), tuple(view.load)]
        assert by_id[5].text == f'swing {deg:.1f} deg'
        colours[deg] = (cable.color.r, cable.color.g, cable.color.b)
    assert len(set(colours.values())) == 3
    assert colours[2.0][1] > colours[2.0][0] and colours[30.0][0] > colours[30.0][1]


def test_the_plan_is_thinned_but_keeps_its_end_and_the_setpoint_is_drawn():
    view = FlightView('world')
    view.vehicle, view.load = np.array([0, 0, 1.0]), np.array([0, 0, 0.38])
    view.setpoint = np.array([0.1, 0.2, 1.0])
    for n in (1, 50, 81, 333, 60000):
        path = np.column_stack([np.linspace(0, 1, n), np.zeros(n), np.full(n, 0.38)])
        view.set_load_path(path)
        by_id = {m.id: m for m in view.markers(0.0).markers}
        points = [(p.x, p.y, p.z) for p in by_id[4].points]
        assert len(points) <= PATH_POINTS + 1 and points[-1] == tuple(path[-1])
        assert points[0] == tuple(path[0])
    assert (by_id[3].pose.position.x, by_id[3].pose.position.y) == (0.1, 0.2)
    view.set_load_path(np.zeros((0, 3)))
    assert 4 not in {m.id for m in view.markers(0.0).markers}
