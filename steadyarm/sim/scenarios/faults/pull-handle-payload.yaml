# Fault injection on pull-handle: the shipped scenario, this fault on top.
# The hand carries a 3 kg payload the controller does not know about (not in the robot
# model, not in the impedance's gravity compensation, not in the base model).
extends: pull-handle
name: pull-handle-payload
faults:
  - {kind: payload, mass: 3.0}                      # [kg]
