# Parameters of the planner node: ros2 run swingfree_ros planner_node --ros-args --params-file params/planner.yaml
swingfree_planner:
  ros__parameters:
    psi_file: ''              # '' = the installed psi_3d.yaml (the paper's); or psi_coupled.yaml
    psi_trial: mean
    cable_length: 0.62        # m
    action_step: 0.05         # m/s^2, grid -3..3 per axis
    rate_hz: 50.0
    max_duration: 15.0        # s
    arrival_radius: 0.05      # m, used when a request's tolerance is 0
    geofence_min: [-2.0, -2.0, 0.0]
    geofence_max: [2.0, 2.0, 2.5]
    frame_id: world
    mocap_timeout: 0.1        # s
    mocap_future_tolerance: 0.05  # s, a pose stamped further ahead of the node clock is refused
    mocap_resync_after: 0.5   # s, every pose refused (or this late) this long: re-anchor the clock
    mocap_margin: 2.0         # m, poses further outside the geofence are refused
    velocity_window: 0.05     # s
    log_dir: ''               # one MCAP per flight here; '' = no logging
    log_after_arrival: 3.0    # s, a flight's log goes on this long after arrival
    replan_lead: 0.1          # s, a new plan takes over this long after its request
    execution: closed_loop    # or open_loop: the plan flown as computed (the paper's)
    swing_limit: 30.0         # deg, closed loop: a larger measured swing aborts to a hold
    max_swing_deg: 0.0        # deg, swing budget: actions keep the predicted swing within it; 0 = none
    goal_horizon: 0.0         # m, plans aim at most this far along the way to the goal; 0 = at the goal
    settle_s: 0.0             # s, near the goal a finite-horizon LQR this long flies to rest; 0 = none
    min_time_s: 0.0           # s, fly the minimum-time trajectory where it reaches the goal within this long; 0 = none
    planning_model: paper     # paper (the paper's equations) or pendulum (the pendulum's)
    swing_feedback_gain: 0.05 # closed loop: the share of the measured swing's disagreement with the model taken in each tick
    mocap_noise_std: 0.001    # m, the swing filter's noise floor (it learns the real one)
    cable_tolerance: 0.4      # refuse to plan (abort in flight) when mocap puts the load this fraction off cable_length
    marker_rate_hz: 20.0      # Hz, the markers topic for Foxglove or RViz; 0 = none
    max_setpoint_speed: 4.0   # m/s, faster plans are refused; no setpoint moves more per tick / rate_hz
    thread_priority: 50       # SCHED_FIFO priority of the setpoint stream's thread, 1-99 (needs rtprio permission, else a warning); 0 = normal scheduling
