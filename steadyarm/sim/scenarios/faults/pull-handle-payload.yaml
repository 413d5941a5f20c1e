# Fault injection on pull-handle (the shipped scenario, same parameters).
# The hand carries a 3 kg payload the controller does not know about (not in the robot
# model, not in the impedance's gravity compensation, not in the base model).
name: pull-handle-payload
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
  - {kind: payload, mass: 3.0}                      # [kg]
