"""swingfree_core: swing-free trajectories for a rotorcraft with a cable-suspended load.

Pure numpy (no ROS): simulators, the learned value function, approximate value iteration,
the greedy planner and its exact fast argmax, baselines and metrics. Method: Faust et al.,
ICRA 2013; the choices made where the paper is ambiguous are in ``docs/method.md``.
"""

__version__ = '0.4.0'
