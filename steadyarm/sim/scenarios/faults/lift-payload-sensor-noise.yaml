# Fault injection on lift-payload (the shipped scenario, same parameters).
# Joint torque sensors with 2 N m of white noise and a 3 N m bias on every joint:
# what the external torque observer is told was measured.
name: lift-payload-sensor-noise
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
  - {kind: torque_sensor, noise_std: 2.0, bias: 3.0}   # [N m]
