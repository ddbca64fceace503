# The coupled value function (swingfree_core/planning/coupled_value.py): per-axis quadratic
# forms with cross terms between position, velocity, swing angle and swing rate, learned by
# the same approximate value iteration as the paper's (docs/method.md, "The coupled value").
name: coupled
features: coupled
gamma: 0.998                  # per 20 ms step: a horizon of about 10 s, longer than a swing
actions: {min: [-3.0, -3.0, -3.0], max: [3.0, 3.0, 3.0], step: 0.05}
maximize: continuous          # the concave quadratic's own maximizer (closed form)
sampling_box:                 # small, so that maximizer mostly stays within the action bounds
  swing_unit: deg
  swing_rate_unit: rad
  min: {position: [-0.075, -0.075, -0.075], velocity: [-0.12, -0.12, -0.12],
        swing: [-0.86, -0.86], swing_rate: [-0.05, -0.05]}
  max: {position: [0.075, 0.075, 0.075], velocity: [0.12, 0.12, 0.12],
        swing: [0.86, 0.86], swing_rate: [0.05, 0.05]}
samples: {initial: 2000, growth: 0}
iterations: 3000
trials: 20
fit: negative_definite        # least squares with both quadratic forms negative semidefinite
tail_fraction: 0.5
reward:                       # R = -(sum of weight * squared component), SI units and radians
  position: 1.0               # |p_xy|^2
  velocity: 0.5               # |v_xy|^2
  swing: 3.0                  # |eta|^2
  swing_rate: 3.0             # |eta_dot|^2
  vertical_position: 30.0     # z^2
  vertical_velocity: 30.0     # v_z^2
load: {cable_length: 0.62, gravity: 9.81}
