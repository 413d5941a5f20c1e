# Fault injection on pull-handle (the shipped scenario, same parameters).
# Joint torque sensors with 2 N m of white noise and a 3 N m bias on every joint:
# what the external torque observer is told was measured.
name: pull-handle-sensor-noise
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
faults:
  - {kind: torque_sensor, noise_std: 2.0, bias: 3.0}   # [N m]
