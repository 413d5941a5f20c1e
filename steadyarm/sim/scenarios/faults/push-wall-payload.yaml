# Fault injection on push-wall: the shipped scenario, this fault on top.
# The hand carries a 3 kg payload the controller does not know about (not in the robot
# model, not in the impedance's gravity compensation, not in the base model).
extends: push-wall
name: push-wall-payload
faults:
  - {kind: payload, mass: 3.0}                      # [kg]
