# Pull a fixed handle with the front feet on a 15 cm step (see stairs-push.yaml for the ground).
name: stairs-pull
robot: spot-arm
ground: [{height: 0.15}, {height: 0.15}, {height: 0.0}, {height: 0.0}]   # fl, fr, hl, hr
task:
  kind: pull-handle
  direction: [-1, 0, 0]
  pull_distance: 0.3
  pull_force: 100.0
  ramp_time: 1.5
friction: 0.6
min_normal_force: 15.0
foot_tolerance: 0.02     # [m] reuse the stance set while the feet move this little: a new set
                         # for feet on a step (not coplanar) takes about 19 s to build today
duration: 2.5
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
