# Fault injection on lift-payload: the shipped scenario, this fault on top.
# 30 % of the base-stabilizer updates are lost at random, and all of them from 0.5 s to 1.5 s
# of the task (while the contact force builds up).
extends: lift-payload
name: lift-payload-drops
faults:
  - {kind: base_updates, drop_probability: 0.3, drop_windows: [[0.5, 1.5]]}  # [-], task time [s]
