# Fault injection on push-wall (the shipped scenario, same parameters).
# A shove on the base from the side while it pushes (a person or a cart), which the
# controller is not told of: it sees the base move.
name: push-wall-shove
robot: spot-arm
task:
  kind: push-wall
  direction: [1, 0, 0]
  wall_distance: 0.08     # [m] gripper sphere to wall at the start
  target_depth: 0.25      # [m] impedance target behind the wall surface
  push_force: 150.0       # [N] feed-forward on top of the impedance
  ramp_time: 1.5          # [s]
friction: 0.6
min_normal_force: 15.0
duration: 4.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
faults:
  - {kind: shove, force: [0, 100, 0], start: 2.5, duration: 0.2}   # [N] world, [s], [s]
