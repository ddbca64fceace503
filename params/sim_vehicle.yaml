# Simulated vehicle and mocap: ros2 run swingfree_ros sim_vehicle --ros-args --params-file params/sim_vehicle.yaml
swingfree_sim_vehicle:
  ros__parameters:
    initial_position: [-1.0, -1.0, 1.0]   # m
    initial_swing: [0.0, 0.0]             # rad (phi, theta)
    physics: point                        # or mujoco: rotors, attitude control, a slack-capable cable
    vehicle_mass: 1.0                     # kg, mujoco physics only
    load_mass: 0.15                       # kg, mujoco physics only
    cable_length: 0.62                    # m
    mocap_rate_hz: 100.0
    frame_id: world
    noise_std: 0.0                        # m
    latency: 0.0                          # s
    dropout: 0.0
    wind: [0.0, 0.0, 0.0]                 # m/s^2, steady force on the load per unit mass
    gust: 0.0                             # m/s^2, amplitude of random gusts
    seed: 0
    kp: 12.0                              # 1/s^2
    kd: 7.0                               # 1/s
    lag: 0.03                             # s
    max_accel: 6.0                        # m/s^2
    thread_priority: 0                    # SCHED_FIFO priority of the physics and mocap thread; 0 = normal scheduling
