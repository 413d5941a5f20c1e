# The hand holds a fixed handle (welded to the world, like a door handle that does not give)
# and pulls it toward the robot: impedance target beyond the handle plus a feed-forward pull.
name: pull-handle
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
