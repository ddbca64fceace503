"""The parameters of ``px4_bridge`` and ``crazyflie_bridge``: default, unit, range.

``params/px4_bridge.yaml`` and ``params/crazyflie_bridge.yaml`` hold exactly these defaults
(tested).
"""

from __future__ import annotations

from .. import defaults as d
from ..parameter_specs import Param, thread_priority

__all__ = ['PX4_BRIDGE_PARAMETERS', 'CRAZYFLIE_BRIDGE_PARAMETERS']

_COMMON = {
    'frame_id': Param(d.FRAME_ID, 'frame of the setpoints accepted (ENU, z up); others are '
                                  'refused', 'str'),
    'rate_hz': Param(50.0, 'rate of the watchdog, and of the hold setpoints sent when the '
                           'stream stops [Hz]', minimum=5.0, maximum=500.0),
    'setpoint_timeout': Param(0.2, 'a setpoint older than this means the stream stopped: hold '
                                   '[s]', minimum=0.02, maximum=5.0),
    'hold_after_loss': Param(1.0, "hold the last position this long after the stream stops, "
                                  "then send nothing so the autopilot's failsafe acts [s]",
                             minimum=0.0, maximum=600.0),
    'thread_priority': thread_priority(0, 'watchdog'),
}

PX4_BRIDGE_PARAMETERS = dict(_COMMON, **{
    'fmu_prefix': Param('/fmu/in', "topic prefix of PX4's inputs, e.g. '/px4_1/fmu/in' for "
                                   'the second vehicle of a multi-vehicle setup', 'str'),
    'offboard_rate_hz': Param(10.0, 'rate of the OffboardControlMode keep-alive; PX4 needs '
                                    'more than 2 Hz [Hz]', minimum=2.5, maximum=100.0),
    'yaw_deg': Param(float('nan'), 'heading to hold, ENU: degrees from east, counterclockwise',
                     minimum=-360.0, maximum=360.0,
                     nan_means='yaw not controlled (PX4 keeps its heading)'),
})

CRAZYFLIE_BRIDGE_PARAMETERS = dict(_COMMON, **{
    'crazyflie': Param('cf231', "name of the Crazyflie in Crazyswarm2's crazyflies.yaml "
                                "(topics '/<name>/cmd_full_state'), or 'all'", 'str'),
    'yaw_deg': Param(0.0, 'heading to hold: degrees from the world x axis, counterclockwise',
                     minimum=-360.0, maximum=360.0),
    'remain_valid_ms': Param(100, 'notify_setpoints_stop: how long the last setpoint stays '
                                  'valid before the high-level commander takes over [ms]',
                             'int', minimum=0, maximum=60000),
})
