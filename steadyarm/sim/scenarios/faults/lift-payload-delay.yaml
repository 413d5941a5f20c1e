# Fault injection on lift-payload (the shipped scenario, same parameters).
# Every base-stabilizer update reaches the arm limiter 50 ms late (computed from the state
# 50 ms ago, stamped with that time): longer than the controller's stale_after (25 ms).
name: lift-payload-delay
robot: spot-arm
task:
  kind: lift-payload
  payload_mass: 5.0       # [kg]
  grasp_time: 0.3         # [s] after settling
  lift_height: 0.1        # [m]
  ramp_time: 1.0          # [s]
friction: 0.6
min_normal_force: 15.0
duration: 3.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
faults:
  - {kind: base_updates, delay: 0.05}                 # [s]
