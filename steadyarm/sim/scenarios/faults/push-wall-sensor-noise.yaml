# Fault injection on push-wall (the shipped scenario, same parameters).
# Joint torque sensors with 2 N m of white noise and a 3 N m bias on every joint:
# what the external torque observer is told was measured.
name: push-wall-sensor-noise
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
  - {kind: torque_sensor, noise_std: 2.0, bias: 3.0}   # [N m]
