"""swingfree_ros: rclpy nodes around swingfree_core (planner, simulated vehicle, mission)."""
