# The coupled planner (docs/method.md, "Beyond the paper's planner"): the coupled value
# function under a 10 deg swing budget, the aim chosen by its governor, with a 1.2 s terminal
# settle. It predicts with the paper's equations; planning_model: pendulum predicts with the
# pendulum's (README, parameters).
# Everything else as in planner.yaml, whose defaults are the paper's planner.
#   ros2 run swingfree_ros planner_node --ros-args --params-file params/planner_coupled.yaml
swingfree_planner:
  ros__parameters:
    psi_file: psi_coupled.yaml  # the installed params/psi_coupled.yaml
    max_swing_deg: 10.0         # deg, swing budget
    goal_horizon: 0.0           # m, none: the budget's governor chooses the aim
    settle_s: 1.2               # s, the terminal settle (LQR to rest)
