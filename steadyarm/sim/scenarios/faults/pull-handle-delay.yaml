# Fault injection on pull-handle: the shipped scenario, this fault on top.
# Every base-stabilizer update reaches the arm limiter 50 ms late (computed from the state
# 50 ms ago, stamped with that time): longer than the controller's stale_after (25 ms).
extends: pull-handle
name: pull-handle-delay
faults:
  - {kind: base_updates, delay: 0.05}                 # [s]
