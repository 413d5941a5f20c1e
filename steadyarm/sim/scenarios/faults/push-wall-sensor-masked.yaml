# Fault injection on push-wall (the shipped scenario, same parameters).
# A torque-sensor bias that cancels the contact signature of this push on Spot's shoulder
# pitch and elbow (the residuals are about -25 and +30 N m in the nominal run): the observer
# sees a false contact before the wall and none while pushing.
name: push-wall-sensor-masked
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
  - {kind: torque_sensor, bias: [0, -25, 30, 0, 0, 0]}  # [N m] per arm joint
