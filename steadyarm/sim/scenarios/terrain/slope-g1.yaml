# Push a wall while standing on a 15 deg incline, facing up the slope. The one `ground` key is
# both what the model is told (StanceParams.ground) and the MuJoCo floor (tilted). The humanoid
# stands upright, its soles turned flat onto the slope by its legs (steadyarm.sim.terrain).
name: slope
robot: g1
ground: {slope_deg: 15, azimuth_deg: 180}   # the floor rises towards +x (the robot faces +x)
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
