# Fault injection on pull-handle (the shipped scenario, same parameters).
# 30 % of the base-stabilizer updates are lost at random, and all of them from 0.5 s to 1.5 s
# of the task (while the contact force builds up).
name: pull-handle-drops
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
  - {kind: base_updates, drop_probability: 0.3, drop_windows: [[0.5, 1.5]]}  # [-], task time [s]
