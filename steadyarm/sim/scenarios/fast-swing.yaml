# Free motion only: the hand swings side to side fast (0.35 m peak to peak at 1.75 Hz) and up
# and down at twice the rate (+-0.058 m). Nothing is touched, so every contact the controller
# reports is a false one. With the limiter off the arm's own reaction rocks the base off a foot
# and slides it; with it on, the swing is slowed to what the base can carry.
name: fast-swing
robot: spot-arm
task:
  kind: fast-swing
  axis: [0, 1, 0]
  amplitude: 0.175        # [m] half the swing
  frequency: 1.75         # [Hz]
  rise: 0.333             # vertical half swing / amplitude, at twice the frequency
friction: 0.6
min_normal_force: 15.0
duration: 4.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
