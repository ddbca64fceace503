# crazyflie_bridge: Crazyswarm2 full-state setpoints from the setpoint stream. Run with
#   ros2 run swingfree_ros crazyflie_bridge --ros-args --params-file params/crazyflie_bridge.yaml
swingfree_crazyflie_bridge:
  ros__parameters:
    # frame of the setpoints accepted (ENU, z up); others are refused
    frame_id: world
    # rate of the watchdog, and of the hold setpoints sent when the stream stops [Hz]
    rate_hz: 50.0
    # a setpoint older than this means the stream stopped: hold [s]
    setpoint_timeout: 0.2
    # hold the last position this long after the stream stops, then send nothing so the autopilot's failsafe acts [s]
    hold_after_loss: 1.0
    # SCHED_FIFO priority of the watchdog thread, 1-99, where the system permits it (else a warning and normal priority); 0: normal scheduling
    thread_priority: 0
    # name of the Crazyflie in Crazyswarm2's crazyflies.yaml (topics '/<name>/cmd_full_state'), or 'all'
    crazyflie: cf231
    # heading to hold: degrees from the world x axis, counterclockwise
    yaw_deg: 0.0
    # notify_setpoints_stop: how long the last setpoint stays valid before the high-level commander takes over [ms]
    remain_valid_ms: 100
