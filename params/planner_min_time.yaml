# The coupled planner with a 12 s minimum-time approach (docs/method.md, "The minimum-time
# approach"): where the goal can be reached at rest within 12 s under the 10 deg budget, the
# plan is the shortest such flight, tracked by the settle's LQR; else the coupled planner of
# planner_coupled.yaml. For a vehicle that tracks its setpoints closely: on a plant whose
# attitude loop lags (the MuJoCo quadrotor) it arrives later than planner_coupled.yaml
# (docs/results.md). The node builds the tracking LQR's table at start-up (about 1.3 s,
# 101 MB), and each plan solves its cone programs (up to 0.07 s on a 2-core AMD EPYC), so a
# new plan takes over replan_lead = 0.3 s after its request, to cover that in flight.
# Everything else as in planner.yaml, whose defaults are the paper's planner.
#   ros2 run swingfree_ros planner_node --ros-args --params-file params/planner_min_time.yaml
swingfree_planner:
  ros__parameters:
    psi_file: psi_coupled.yaml  # the installed params/psi_coupled.yaml
    max_swing_deg: 10.0         # deg, swing budget
    goal_horizon: 0.0           # m, none: the budget's governor chooses the aim
    settle_s: 1.2               # s, the terminal settle (LQR to rest)
    min_time_s: 12.0            # s, the longest minimum-time approach
    replan_lead: 0.3            # s, a new plan takes over this long after its request
