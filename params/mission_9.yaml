# Nine segments at several altitudes inside a 4 x 4 x 2 m arena (x, y in [-2, 2], z in [0, 2]).
# The vehicle starts at (-1, -1, 1), the simulated vehicle's default. Every waypoint keeps the
# load, 0.62 m below the vehicle, above the floor (z = 0), as the planner's geofence demands.
frame_id: world
waypoints:
  - [1.0, 1.0, 1.0]
  - [1.0, -1.0, 1.5]
  - [-1.0, -1.0, 0.7]
  - [-1.0, 1.0, 1.6]
  - [0.0, 0.0, 1.0]
  - [1.5, 0.0, 0.8]
  - [0.0, 1.5, 1.7]
  - [-1.5, 0.0, 1.2]
  - [0.0, 0.0, 1.0]
start: [-1.0, -1.0, 1.0]
