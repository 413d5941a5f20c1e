# Push a wall while standing on a 15 deg incline, across the slope. The one `ground` key is
# both what the model is told (StanceParams.ground) and the MuJoCo floor (tilted, the robot
# placed on it: here upright, its uphill feet raised by leg IK).
name: slope-across
robot: spot-arm
ground: {slope_deg: 15, azimuth_deg: 90}    # the floor rises towards -y: the robot stands across it
slope_pose: upright      # base level, the uphill feet raised by leg IK (tilted, the uphill feet
                         # carry 5-15 N of 553 N before any push: the centre of gravity 0.12 m downhill)
task:
  kind: push-wall
  direction: [1, 0, 0]
  wall_distance: 0.08
  target_depth: 0.25
  push_force: 150.0
  ramp_time: 1.5
friction: 0.6
min_normal_force: 15.0
duration: 2.5
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
