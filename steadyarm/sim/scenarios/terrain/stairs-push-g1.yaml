# Push a wall with the right sole on a 15 cm step. The per-foot `ground` is what the model is
# told (StanceParams.ground: 0.15 m under the right sole, 0 under the left) and what MuJoCo
# gets (a step box under the raised sole); the standing pose raises those feet by leg IK, the
# base and the other feet fixed (steadyarm.sim.leg_ik).
name: stairs-push
robot: g1
ground: [{height: 0.0}, {height: 0.15}]   # left sole on the floor, right sole on the step
task:
  kind: push-wall
  direction: [1, 0, 0]
  wall_distance: 0.08
  target_depth: 0.25
  push_force: 150.0
  ramp_time: 1.5
friction: 0.6
min_normal_force: 15.0
duration: 4.0      # [s] the g1 arm (25 N m) needs the time to build its push
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
