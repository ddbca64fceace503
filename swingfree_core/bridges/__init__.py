"""Setpoints for the autopilots labs fly: PX4 (uXRCE-DDS, px4_msgs) and Crazyflie
(Crazyswarm2). Pure conversions and the relay's timing; no ROS import."""
