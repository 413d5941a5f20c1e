# Fault injection on pull-handle: the shipped scenario, this fault on top.
# The floor is more slippery than the controller assumes: 0.3 in MuJoCo, 0.6 in the model.
extends: pull-handle
name: pull-handle-friction
faults:
  - {kind: friction, true_friction: 0.3}               # [-]
