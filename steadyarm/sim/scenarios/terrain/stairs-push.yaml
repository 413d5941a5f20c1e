# Push a wall with the front feet on a 15 cm step. The per-foot `ground` is what the model is
# told (StanceParams.ground: 0.15 m under the front feet, 0 under the hind ones) and what MuJoCo
# gets (a step box under the raised feet); the standing pose raises those feet by leg IK, the
# base and the other feet fixed (steadyarm.sim.leg_ik).
name: stairs-push
robot: spot-arm
ground: [{height: 0.15}, {height: 0.15}, {height: 0.0}, {height: 0.0}]   # fl, fr, hl, hr
task:
  kind: push-wall
  direction: [1, 0, 0]
  wall_distance: 0.08
  target_depth: 0.25
  push_force: 150.0
  ramp_time: 1.5
friction: 0.6
min_normal_force: 15.0
foot_tolerance: 0.02     # [m] reuse the stance set while the feet move this little: a new set
                         # for feet on a step (not coplanar) takes about 19 s to build today
duration: 2.5
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
