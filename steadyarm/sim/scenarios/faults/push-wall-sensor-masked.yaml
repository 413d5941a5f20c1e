# Fault injection on push-wall: the shipped scenario, this fault on top.
# A torque-sensor bias that cancels the contact signature of this push on Spot's shoulder
# pitch and elbow (the residuals are about -25 and +30 N m in the nominal run): the observer
# sees a false contact before the wall and none while pushing.
extends: push-wall
name: push-wall-sensor-masked
faults:
  - {kind: torque_sensor, bias: [0, -25, 30, 0, 0, 0]}  # [N m] per arm joint
