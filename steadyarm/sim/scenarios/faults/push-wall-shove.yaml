# Fault injection on push-wall: the shipped scenario, this fault on top.
# A shove on the base from the side while it pushes (a person or a cart), which the
# controller is not told of: it sees the base move.
extends: push-wall
name: push-wall-shove
faults:
  - {kind: shove, force: [0, 100, 0], start: 2.5, duration: 0.2}   # [N] world, [s], [s]
