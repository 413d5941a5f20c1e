# Pull a fixed handle with the right sole on a 15 cm step (see stairs-push.yaml for the ground).
name: stairs-pull
robot: g1
ground: [{height: 0.0}, {height: 0.15}]   # left sole on the floor, right sole on the step
task:
  kind: pull-handle
  direction: [-1, 0, 0]
  pull_distance: 0.3
  pull_force: 100.0
  ramp_time: 1.5
friction: 0.6
min_normal_force: 15.0
duration: 4.0      # [s] the g1 arm (25 N m) needs the time to build its push
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
