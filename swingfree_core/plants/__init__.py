"""Physics-engine stand-ins for hardware: a MuJoCo quadrotor with rotors, attitude control
and a cable that can go slack. No ROS."""
