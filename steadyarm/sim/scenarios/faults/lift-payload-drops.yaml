# Fault injection on lift-payload (the shipped scenario, same parameters).
# 30 % of the base-stabilizer updates are lost at random, and all of them from 0.5 s to 1.5 s
# of the task (while the contact force builds up).
name: lift-payload-drops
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
  - {kind: base_updates, drop_probability: 0.3, drop_windows: [[0.5, 1.5]]}  # [-], task time [s]
