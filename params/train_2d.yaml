# The paper's Table I, 2D configuration (used for the flight experiments).
name: 2d
gamma: 0.9
actions: {min: [-3.0, -3.0, 0.0], max: [3.0, 3.0, 0.0], step: 0.05}   # 121^2 = 14641 actions
sampling_box:
  swing_unit: deg
  swing_rate_unit: rad
  min: {position: [-1, -1, -1], velocity: [-3, -3, -3], swing: [-10, -10], swing_rate: [-10, -10]}
  max: {position: [1, 1, 1], velocity: [3, 3, 3], swing: [10, 10], swing_rate: [10, 10]}
samples:
  initial: 200
  growth: 0.0                 # constant 200
iterations: 300
trials: 40
fit: nonpositive
tail_fraction: 0.5
reward:
  weights: [10000.0, 750.0, 1.0]
  equilibrium_bonus: 14.0
  ground_penalty: 10000.0
  equilibrium_radius: 0.05
  ground_z: 0.11              # r3 fires where z < ground_z (z relative to the goal) [m];
                              # 0.11 reproduces the paper's published psi (docs/method.md)
load: {cable_length: 0.62, gravity: 9.81}
