# Fault injection on lift-payload (the shipped scenario, same parameters).
# The hand carries 6 kg the controller does not know about (not in the robot model, not in
# the impedance's gravity compensation, not in the base model) on top of the 5 kg payload it
# lifts: 11 kg in the hand, Spot arm's peak rating.
name: lift-payload-payload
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
  - {kind: payload, mass: 6.0}                      # [kg]
