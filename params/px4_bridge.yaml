# px4_bridge: PX4 offboard input from the setpoint stream. Run with
#   ros2 run swingfree_ros px4_bridge --ros-args --params-file params/px4_bridge.yaml
swingfree_px4_bridge:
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
    # topic prefix of PX4's inputs, e.g. '/px4_1/fmu/in' for the second vehicle of a multi-vehicle setup
    fmu_prefix: /fmu/in
    # rate of the OffboardControlMode keep-alive; PX4 needs more than 2 Hz [Hz]
    offboard_rate_hz: 10.0
    # heading to hold, ENU: degrees from east, counterclockwise; NaN (.nan): yaw not controlled (PX4 keeps its heading)
    yaw_deg: .nan
