# The end effector drives into a wall in front of the robot; the impedance target is behind the
# wall and a feed-forward force is added, together well beyond what the base can hold.
name: push-wall
robot: spot-arm
task:
  kind: push-wall
  direction: [1, 0, 0]
  wall_distance: 0.08     # [m] gripper sphere to wall at the start
  target_depth: 0.25      # [m] impedance target behind the wall surface
  push_force: 150.0       # [N] feed-forward on top of the impedance
  ramp_time: 1.5          # [s]
robots:
  # The G1's arm (25 N m, wrists 5 N m) is almost straight in its default pose: its hand would
  # ride up the wall until the arm is a strut. From `push` (elbow bent) and with a slower ramp
  # (the hand meets the wall at about half the speed, a smaller impact) it loads its base.
  g1: {start_pose: push, task: {ramp_time: 3.0}}
friction: 0.6
min_normal_force: 15.0
duration: 4.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
