"""The parameters of the planner node and the simulated vehicle: default, unit, range.

``params/planner.yaml`` and ``params/sim_vehicle.yaml`` hold exactly these defaults (tested).
Ranges keep every plan bounded in time and memory before it starts: at most
``max_duration * rate_hz`` = 60 000 steps.
"""

from __future__ import annotations

from .. import defaults as d
from ..dynamics.planning_models import PLANNING_MODEL_NAMES
from ..dynamics.vehicle import TrackingGains
from ..parameter_specs import Param, thread_priority

__all__ = ['PLANNER_PARAMETERS', 'SIM_VEHICLE_PARAMETERS']

PLANNER_PARAMETERS = {
    'psi_file': Param('', 'psi file (YAML) of the learned value function, a path or the name of '
                          "an installed one (psi_3d.yaml, the paper's; psi_coupled.yaml); "
                          'empty: the installed psi_3d.yaml', 'str'),
    'psi_trial': Param('mean', "which psi of the file: 'mean' or a trial index", 'trial'),
    'cable_length': Param(d.CABLE_LENGTH_M, 'cable length from attachment point to load '
                                            'centre [m]', minimum=0.05, maximum=10.0),
    'action_step': Param(d.ACTION_STEP_M_S2, 'spacing of the acceleration grid (-3..3 m/s^2 '
                                             'per axis) [m/s^2]', minimum=0.005, maximum=3.0),
    'rate_hz': Param(1.0 / d.TAU_S, 'setpoint stream rate [Hz]; also the planning step',
                     minimum=1.0, maximum=500.0),
    'max_duration': Param(d.MAX_DURATION_S, 'longest plan accepted [s]', minimum=0.1,
                          maximum=120.0),
    'arrival_radius': Param(d.ARRIVAL_RADIUS_M, 'default arrival radius when the request '
                                                'tolerance is 0 [m]', minimum=0.001,
                            maximum=10.0),
    'geofence_min': Param([-2.0, -2.0, 0.0], 'geofence lower corner (x, y, z), frame_id [m]; '
                                             'vehicle and load stay inside', 'vec3',
                          minimum=-1e4, maximum=1e4),
    'geofence_max': Param([2.0, 2.0, 2.5], 'geofence upper corner (x, y, z), frame_id [m]',
                          'vec3', minimum=-1e4, maximum=1e4),
    'frame_id': Param(d.FRAME_ID, 'frame of goals, mocap poses and setpoints (ENU, z up)',
                      'str'),
    'mocap_timeout': Param(0.1, 'mocap older than this is stale: no plan from it [s]',
                           minimum=0.001, maximum=10.0),
    'mocap_future_tolerance': Param(0.05, 'a pose stamped further ahead of the node clock is '
                                          'refused [s]', minimum=0.0, maximum=10.0),
    'mocap_resync_after': Param(0.5, 'every pose refused or this late for this long: '
                                     're-anchor the mocap clock [s]', minimum=0.05,
                                maximum=60.0),
    'mocap_margin': Param(2.0, 'a pose further than this outside the geofence is refused as '
                               'not plausible [m]', minimum=0.0, maximum=1000.0),
    'velocity_window': Param(0.05, 'history used to estimate velocities and swing rates [s]',
                             minimum=0.005, maximum=1.0),
    'log_dir': Param('', 'directory for one MCAP flight log per plan (created if missing); '
                         'empty: no logging', 'str'),
    'log_after_arrival': Param(d.HOLD_S, 'keep recording a flight this long after arrival [s]',
                               minimum=0.0, maximum=600.0),
    'replan_lead': Param(0.1, 'a new plan takes over this long after its request, from the '
                              'state then commanded; longer than planning takes [s]',
                         minimum=0.02, maximum=5.0),
    'execution': Param('closed_loop', "closed_loop: every tick chooses the greedy action from "
                                      "the measured swing, and damps it after arrival; "
                                      "open_loop: the plan is flown as computed (the paper's)",
                       'str', choices=('closed_loop', 'open_loop')),
    'swing_limit': Param(30.0, 'closed loop: a measured swing beyond this aborts to a hold [deg]',
                         minimum=1.0, maximum=80.0),
    'max_swing_deg': Param(0.0, 'swing budget: every greedy action keeps the predicted swing '
                                '(free-pendulum amplitude of the next state) within this while '
                                "some action can; 0: none (the paper's rule) [deg]",
                           minimum=0.0, maximum=80.0),
    'goal_horizon': Param(0.0, 'plans aim at most this far along the line to the goal, so a '
                               'far goal is approached at a speed the plan can brake from; '
                               "0: at the goal (the paper's rule) [m]", minimum=0.0,
                          maximum=1e4),
    'settle_s': Param(0.0, 'near the goal a finite-horizon LQR flies the last stretch to '
                           'rest: this long, or the shortest up to 2 s longer that stays '
                           'within 80% of the action limits and the swing budget; 0: none '
                           "(the paper's rule) [s]", minimum=0.0,
                      maximum=d.MAX_SETTLE_S),
    'min_time_s': Param(0.0, 'where the goal can be reached at rest from the start within '
                             'this long under the swing budget (without one, 10 deg), fly the '
                             "minimum-time trajectory, tracked by the settle's LQR; needs "
                             "settle_s; 0: none (the paper's rule) [s]", minimum=0.0,
                        maximum=d.MAX_MIN_TIME_S),
    'planning_model': Param('paper', "the model plans predict with: paper (the paper's "
                                     "equations, in which accelerating down stiffens the "
                                     "pendulum); pendulum (the pendulum's equations, in which it "
                                     'softens it, as on a real vehicle)', 'str',
                            choices=PLANNING_MODEL_NAMES),
    'swing_feedback_gain': Param(d.SWING_FEEDBACK_GAIN, 'closed loop: how much of the measured '
                                 "swing's disagreement with the model's prediction is taken in "
                                 'each tick; 1: every measurement as it is', minimum=0.001,
                                 maximum=1.0),
    'mocap_noise_std': Param(0.001, "the swing estimator's mocap position noise per "
                                    'coordinate [m]', minimum=1e-5, maximum=0.05),
    'cable_tolerance': Param(0.4, 'refuse to plan when the mocap vehicle-load distance '
                                   'differs from cable_length by more than this fraction',
                             minimum=0.01, maximum=1.0),
    'marker_rate_hz': Param(20.0, 'rate of the markers topic (vehicle, cable, load, predicted '
                                  'load path) for Foxglove or RViz; 0: none [Hz]', minimum=0.0,
                            maximum=100.0),
    'max_setpoint_speed': Param(4.0, 'plans faster than this are refused, and no setpoint moves '
                                     'more than this / rate_hz from the last one [m/s]',
                                minimum=0.05, maximum=50.0),
    'thread_priority': thread_priority(50, 'setpoint stream'),
}

SIM_VEHICLE_PARAMETERS = {
    'physics': Param('point', 'point: a point mass tracking setpoints through a PD law and a '
                              'lag, load on a rigid rod; mujoco: a quadrotor with rotors, '
                              'cascaded attitude control and a cable that can go slack', 'str',
                     choices=('point', 'mujoco')),
    'vehicle_mass': Param(1.0, 'mujoco physics: mass of the vehicle without its load [kg]',
                          minimum=0.02, maximum=50.0),
    'load_mass': Param(0.15, 'mujoco physics: mass of the load [kg]', minimum=0.001,
                       maximum=50.0),
    'initial_position': Param([-1.0, -1.0, 1.0], 'start position (x, y, z) in frame_id [m]',
                              'vec3', minimum=-1e4, maximum=1e4),
    'initial_swing': Param([0.0, 0.0], 'start load angles (phi, theta) [rad]', 'vec2',
                           minimum=-1.5, maximum=1.5),
    'cable_length': Param(d.CABLE_LENGTH_M, 'cable length [m]', minimum=0.05, maximum=10.0),
    'mocap_rate_hz': Param(100.0, 'rate of the mocap poses [Hz]', minimum=1.0, maximum=2000.0),
    'frame_id': Param(d.FRAME_ID, 'frame of the poses and of the setpoints it accepts', 'str'),
    'noise_std': Param(0.0, 'Gaussian noise on each mocap coordinate [m]', minimum=0.0,
                       maximum=1.0),
    'latency': Param(0.0, 'mocap delivery delay; stamps stay the capture time [s]',
                     minimum=0.0, maximum=10.0),
    'dropout': Param(0.0, 'probability that a mocap sample is lost', minimum=0.0, maximum=1.0),
    'wind': Param([0.0, 0.0, 0.0], 'steady force on the load per unit mass (x, y, z), frame_id '
                                   '[m/s^2]; also set at run time on disturbance/wind', 'vec3',
                  minimum=-20.0, maximum=20.0),
    'gust': Param(0.0, 'amplitude of random gusts on the load (about 0.5 Hz) [m/s^2]',
                  minimum=0.0, maximum=20.0),
    'seed': Param(0, 'random seed of noise and dropouts', 'int', minimum=0, maximum=2**63 - 1),
    'kp': Param(TrackingGains.kp, 'point physics: position gain of the simulated autopilot '
                                  '[1/s^2]',
                minimum=0.0, maximum=1e4),
    'kd': Param(TrackingGains.kd, 'point physics: velocity gain of the simulated autopilot '
                                  '[1/s]',
                minimum=0.0, maximum=1e4),
    'lag': Param(TrackingGains.lag, 'point physics: first-order lag of the achieved '
                                    'acceleration [s]',
                 minimum=0.0, maximum=10.0),
    'max_accel': Param(TrackingGains.max_accel, 'point physics: per-axis limit of the '
                                                'commanded acceleration [m/s^2]',
                       minimum=0.01, maximum=100.0),
    'thread_priority': thread_priority(0, 'physics and mocap'),
}
