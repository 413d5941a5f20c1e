# Fault injection on push-wall: the shipped scenario, this fault on top.
# Every base-stabilizer update reaches the arm limiter 20 ms late: shorter than the
# controller's stale_after (25 ms), so it never goes stale and nothing is flagged.
extends: push-wall
name: push-wall-delay-short
faults:
  - {kind: base_updates, delay: 0.02}                 # [s]
