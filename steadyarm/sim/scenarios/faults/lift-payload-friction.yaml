# Fault injection on lift-payload: the shipped scenario, this fault on top.
# The floor is more slippery than the controller assumes: 0.3 in MuJoCo, 0.6 in the model.
extends: lift-payload
name: lift-payload-friction
faults:
  - {kind: friction, true_friction: 0.3}               # [-]
