# Fault injection on pull-handle: the shipped scenario, this fault on top.
# Joint torque sensors with 2 N m of white noise and a 3 N m bias on every joint:
# what the external torque observer is told was measured.
extends: pull-handle
name: pull-handle-sensor-noise
faults:
  - {kind: torque_sensor, noise_std: 2.0, bias: 3.0}   # [N m]
