# The paper's Table I, 3D configuration. Readings of ambiguous entries: docs/method.md.
name: 3d
gamma: 0.9
actions: {min: [-3.0, -3.0, -3.0], max: [3.0, 3.0, 3.0], step: 0.5}   # 13^3 = 2197 actions
sampling_box:
  swing_unit: deg
  swing_rate_unit: rad        # Table I's "(-10, -10)..(10, 10)" read as rad/s
  min: {position: [-1, -1, -1], velocity: [-3, -3, -3], swing: [-10, -10], swing_rate: [-10, -10]}
  max: {position: [1, 1, 1], velocity: [3, 3, 3], swing: [10, 10], swing_rate: [10, 10]}
samples:                      # n_k = initial + growth * k: "grows linearly with the iteration"
  initial: 200
  growth: 1.8                 # 200 samples in iteration 0, 2000 in iteration 1000
iterations: 1000
trials: 100
fit: nonpositive              # least squares with psi <= 0 (Proposition A.1)
tail_fraction: 0.5            # a trial's psi: mean of the iterates over the last half
reward:
  weights: [10000.0, 750.0, 1.0]
  equilibrium_bonus: 14.0
  ground_penalty: 10000.0
  equilibrium_radius: 0.05
  ground_z: 0.11              # r3 fires where z < ground_z (z relative to the goal) [m];
                              # 0.11 reproduces the paper's published psi (docs/method.md)
load: {cable_length: 0.62, gravity: 9.81}
