# The arm holds a push on a wall while the hind legs step, one after the other: each lifts 5 cm,
# moves 10 cm back and lands (the stance changes four times during the push). The gait is
# what the scenario knows, so the runner gives the controller's base tick the feet in contact
# every tick (in_contact false for the swing foot), as a user's contact estimate would; the
# model is rebuilt for each stance. The hind legs step: with the arm out in front spot-arm's
# centre of gravity is forward, outside the triangle of three feet when a front foot lifts.
name: step-while-pushing
robot: spot-arm
task:
  kind: push-wall
  direction: [1, 0, 0]
  wall_distance: 0.08
  target_depth: 0.10      # [m] a held push of about 120 N: under the four-foot limit (244 N),
                          # far over the three-foot one (41 N)
  push_force: 40.0
  ramp_time: 1.5
# task time [s]; foot 2 = hl, 3 = hr. Back, not forward: the stance widens behind, and with
# hr lifted after hl moved 10 cm forward the model leaves 6.7 N of push (73 N after a step back)
gait:
  - {foot: 2, start: 1.6, duration: 0.6, lift: 0.05, move: [-0.1, 0, 0]}
  - {foot: 3, start: 2.4, duration: 0.6, lift: 0.05, move: [-0.1, 0, 0]}
friction: 0.6
min_normal_force: 15.0
duration: 4.0
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
