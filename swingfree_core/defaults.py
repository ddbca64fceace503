"""The facts that several layers share, each stated once.

Units are SI (metres, seconds, radians); the world frame is ENU with z up.
"""

from __future__ import annotations

__all__ = ['CABLE_LENGTH_M', 'GRAVITY_M_S2', 'TAU_S', 'MAX_DURATION_S', 'ARRIVAL_RADIUS_M',
           'ARRIVAL_SPEED_M_S', 'ARRIVAL_SWING_DEG', 'ACTION_LIMIT_M_S2', 'ACTION_STEP_M_S2',
           'HOLD_S', 'FRAME_ID', 'SWING_FEEDBACK_GAIN', 'MAX_SETTLE_S']

#: The experiments' cable: attachment point to load centre [m] (a 45 g load on 0.62 m).
CABLE_LENGTH_M = 0.62
#: Gravitational acceleration [m/s^2].
GRAVITY_M_S2 = 9.81
#: Planning and setpoint step [s] (50 Hz).
TAU_S = 0.02
#: Longest trajectory the planner generates [s] (the paper's 15 s).
MAX_DURATION_S = 15.0
#: Longest terminal settle [s] a planner accepts (``GreedyPlanner(settle_s=...)``).
MAX_SETTLE_S = 5.0
#: Longest minimum-time approach [s] a planner accepts (``GreedyPlanner(min_time_s=...)``):
#: its tracking LQR's table of responses grows with the square of it (101 MB at 12 s), and
#: 12 s reaches the farthest Table II start, (-20,-20,15), under budgets down to 6 deg.
MAX_MIN_TIME_S = 12.0
#: Arrival rule: radius [m], speed [m/s] and free-pendulum swing amplitude [deg].
ARRIVAL_RADIUS_M = 0.05
ARRIVAL_SPEED_M_S = 0.05
ARRIVAL_SWING_DEG = 1.0
#: Per-axis bound of the acceleration actions [m/s^2] and the fine grid's spacing [m/s^2].
ACTION_LIMIT_M_S2 = 3.0
ACTION_STEP_M_S2 = 0.05
#: How long a vehicle holds position after a trajectory when residual swing is measured [s].
HOLD_S = 3.0
#: Default world frame of goals, poses and setpoints.
FRAME_ID = 'world'
# The closed loop's trust in each swing measurement against the model's prediction (a fixed
# observer gain per 50 Hz tick). 1 takes every measurement as it is: that limit-cycles on a
# vehicle with attitude lag (the MuJoCo plant, docs/results.md); 0.05 corrects the prediction
# with a time constant of about 0.4 s and was robust on both plants.
SWING_FEEDBACK_GAIN = 0.05
