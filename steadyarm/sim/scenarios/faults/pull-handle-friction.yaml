# Fault injection on pull-handle (the shipped scenario, same parameters).
# The floor is more slippery than the controller assumes: 0.3 in MuJoCo, 0.6 in the model.
name: pull-handle-friction
robot: spot-arm
task:
  kind: pull-handle
  direction: [-1, 0, 0]
  pull_distance: 0.3      # [m] impedance target beyond the handle
  pull_force: 100.0       # [N] feed-forward
  ramp_time: 1.5          # [s]
friction: 0.6
min_normal_force: 15.0
duration: 4.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
faults:
  - {kind: friction, true_friction: 0.3}               # [-]
