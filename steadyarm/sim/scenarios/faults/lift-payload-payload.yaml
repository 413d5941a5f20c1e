# Fault injection on lift-payload: the shipped scenario, this fault on top.
# The hand carries 6 kg the controller does not know about (not in the robot model, not in
# the impedance's gravity compensation, not in the base model) on top of the 5 kg payload it
# lifts: 11 kg in the hand, Spot arm's peak rating.
extends: lift-payload
name: lift-payload-payload
faults:
  - {kind: payload, mass: 6.0}                      # [kg]
