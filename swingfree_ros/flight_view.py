"""What Foxglove (or RViz) draws of a flight: ``markers``, a visualization_msgs/MarkerArray.

Namespace ``swingfree``, all in the planner's ``frame_id`` (the mocap world; there is no TF
tree to publish, so a viewer's display frame is set to it):

====  ==============  ===============================================================
 id    type            what
====  ==============  ===============================================================
 0     CYLINDER        the vehicle, at its latest mocap position
 1     LINE_LIST       the cable, vehicle to load; green below 5 deg of swing, amber
                       below 15 deg, red beyond
 2     SPHERE          the load, at its latest mocap position
 3     SPHERE          the setpoint last sent
 4     LINE_STRIP      the predicted load path of the current plan
 5     TEXT_VIEW_FACING  the swing angle [deg], above the vehicle
====  ==============  ===============================================================

Published at ``marker_rate_hz`` from the executor (not the setpoint stream's thread) and
recorded into the flight's MCAP, so a replayed log shows the load swinging.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from swingfree_core.dynamics.state import angles_swing_deg, swing_angles_from_positions

from .conversions import seconds_to_stamp

__all__ = ['FlightView', 'MARKER_NAMESPACE']

MARKER_NAMESPACE = 'swingfree'
VEHICLE, CABLE, LOAD, SETPOINT, LOAD_PATH, SWING_TEXT = range(6)
PATH_POINTS = 80  # the predicted path is thinned to about this many points


def _swing_colour(deg: float) -> tuple[float, float, float]:
    if deg < 5.0:
        return 0.2, 0.8, 0.3
    return (1.0, 0.65, 0.0) if deg < 15.0 else (0.9, 0.1, 0.1)


class FlightView:
    """Builds the marker array from the latest poses, setpoint and plan."""

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self.vehicle: np.ndarray | None = None
        self.load: np.ndarray | None = None
        self.setpoint: np.ndarray | None = None
        self.load_path: list[Point] = []

    def start(self, node, rate_hz: float, recorder) -> str:
        """Publish on ``markers`` at ``rate_hz`` (0: never) from ``node``'s executor, and
        record each array with ``recorder``; the topic's resolved name."""
        self._pub = node.create_publisher(MarkerArray, 'markers', 10)
        self._recorder, self._clock = recorder, node.get_clock()
        if rate_hz > 0:
            node.create_timer(1.0 / rate_hz, self._publish)
        return self._pub.topic_name

    def _publish(self) -> None:
        now = self._clock.now().nanoseconds * 1e-9
        msg = self.markers(now)
        if msg is not None:
            self._pub.publish(msg)
            self._recorder.write(self._pub.topic_name, msg, now)

    def set_load_path(self, positions: np.ndarray) -> None:
        """The plan's predicted load positions (n, 3) [m], thinned for drawing."""
        positions = np.asarray(positions, float)
        step = max(1, -(-len(positions) // PATH_POINTS))  # ceil: at most PATH_POINTS + 1
        keep = np.r_[positions[::step], positions[-1:]] if len(positions) else positions
        self.load_path = [_point(p) for p in keep]

    def markers(self, now: float) -> MarkerArray | None:
        """The array, or None before both vehicle and load have been seen."""
        if self.vehicle is None or self.load is None:
            return None
        vehicle_at, load_at = np.asarray(self.vehicle, float), np.asarray(self.load, float)
        swing = float(angles_swing_deg(swing_angles_from_positions(vehicle_at, load_at)))
        out = MarkerArray()
        vehicle = self._marker(VEHICLE, Marker.CYLINDER, now, (0.35, 0.35, 0.06),
                               (0.25, 0.35, 0.6, 1.0), vehicle_at)
        cable = self._marker(CABLE, Marker.LINE_LIST, now, (0.01, 0.0, 0.0),
                             _swing_colour(swing) + (1.0,))
        cable.points = [_point(vehicle_at), _point(load_at)]
        load = self._marker(LOAD, Marker.SPHERE, now, (0.08, 0.08, 0.08),
                            (1.0, 0.5, 0.1, 1.0), load_at)
        text = self._marker(SWING_TEXT, Marker.TEXT_VIEW_FACING, now, (0.0, 0.0, 0.1),
                            (1.0, 1.0, 1.0, 1.0), vehicle_at + [0.0, 0.0, 0.25])
        text.text = f'swing {swing:.1f} deg'
        out.markers = [vehicle, cable, load, text]
        if self.setpoint is not None:
            out.markers.append(self._marker(SETPOINT, Marker.SPHERE, now, (0.05, 0.05, 0.05),
                                            (0.2, 1.0, 0.4, 0.6), self.setpoint))
        if self.load_path:
            path = self._marker(LOAD_PATH, Marker.LINE_STRIP, now, (0.006, 0.0, 0.0),
                                (1.0, 0.5, 0.1, 0.5))
            path.points = self.load_path
            out.markers.append(path)
        return out

    def _marker(self, marker_id: int, kind: int, now: float, scale, rgba,
                position=None) -> Marker:
        m = Marker()
        m.header.frame_id = self.frame_id
        m.header.stamp = seconds_to_stamp(now)
        m.ns, m.id, m.type, m.action = MARKER_NAMESPACE, marker_id, kind, Marker.ADD
        m.pose.orientation.w = 1.0
        if position is not None:
            m.pose.position = _point(position)
        m.scale.x, m.scale.y, m.scale.z = (float(s) for s in scale)
        m.color.r, m.color.g, m.color.b, m.color.a = (float(c) for c in rgba)
        return m


def _point(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
