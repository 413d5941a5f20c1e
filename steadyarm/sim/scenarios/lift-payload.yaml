# The hand grasps a payload at reach (its mass appears on the hand at the grasp time) and lifts
# it 10 cm. Spot's arm datasheet: up to 11 kg, 5 kg continuous at 0.5 m.
name: lift-payload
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
