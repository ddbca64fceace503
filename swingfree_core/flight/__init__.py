"""Flight: what the planner node decides, free of ROS. Request checks, the geofence, planning
a flight from a world-frame state, and the flight state machine with its status events.
Imports from ``planning`` and ``dynamics`` below it."""
