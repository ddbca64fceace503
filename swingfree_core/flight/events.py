"""The flight's states and the status events the node publishes (std_msgs/String, JSON)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum

__all__ = ['FlightState', 'StatusEvent']


class FlightState(str, Enum):
    """Where the flight state machine is.

    ``idle``: holding a point, no plan yet; ``flying``: following a plan; ``arrived``: the
    plan has ended and its final point is held; ``aborted``: a plan was replaced before its
    end.
    """

    IDLE = 'idle'
    FLYING = 'flying'
    ARRIVED = 'arrived'
    ABORTED = 'aborted'

    def __str__(self) -> str:
        return self.value


@dataclass
class StatusEvent:
    """One status message: a change of state, a refused request or a heartbeat.

    Attributes
    ----------
    state : the flight state it reports
    plan_id : the plan it concerns (0 before the first)
    reason : why, in words
    stamp : node time [s]
    plan_start, plan_duration, goal : the active plan's time zero [s], length [s] and goal
        (3,) [m, frame_id], where a plan exists
    refused : the event answers a refused request
    heartbeat : the periodic report (its counters are in ``details``)
    notice : a report that changes no state (mocap stale or back, clock re-anchored)
    request_id : which request a refusal answers, so clients never pair it with another
    details : further JSON-able fields (heartbeat counters, fault counts)
    """

    state: FlightState
    plan_id: int
    reason: str
    stamp: float
    plan_start: float | None = None
    plan_duration: float | None = None
    goal: list[float] | None = None
    refused: bool = False
    heartbeat: bool = False
    notice: bool = False
    request_id: int | None = None
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON object: unset optional fields and false flags are left out."""
        out: dict = {'state': FlightState(self.state).value, 'plan_id': int(self.plan_id),
                     'reason': self.reason, 'stamp': round(float(self.stamp), 6)}
        for name in ('plan_start', 'plan_duration', 'goal', 'request_id'):
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        if self.refused:
            out['refused'] = True
        if self.heartbeat:
            out['heartbeat'] = True
        if self.notice:
            out['notice'] = True
        out.update(self.details)
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict())
