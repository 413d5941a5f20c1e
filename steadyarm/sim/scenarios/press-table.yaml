# The hand pushes down on a table in front of the robot.
name: press-table
robot: spot-arm
task:
  kind: press-table
  table_distance: 0.05    # [m] gripper sphere above the table top at the start
  target_depth: 0.2       # [m] impedance target below the top
  press_force: 60.0       # [N] feed-forward down
  ramp_time: 1.5          # [s]
friction: 0.6
min_normal_force: 15.0
duration: 4.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
