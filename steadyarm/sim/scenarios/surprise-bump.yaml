# The hand swings sideways as planned; an obstacle the plan does not know is in its way.
name: surprise-bump
robot: spot-arm
task:
  kind: surprise-bump
  axis: [0, 1, 0]
  amplitude: 0.25             # [m] planned half swing
  frequency: 0.4              # [Hz]
  obstacle_offset: [0, 0.14, 0]   # [m] from the end effector's start point
  obstacle_size: [0.1, 0.02, 0.3] # [m] half sizes
friction: 0.6
min_normal_force: 15.0
duration: 4.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
