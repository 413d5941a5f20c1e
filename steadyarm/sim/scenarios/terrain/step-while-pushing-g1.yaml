# The G1's hand holds a push on a wall while it steps: first the right sole, then the left, each
# lifts 2 cm, moves 10 cm forward and lands (the stance changes four times during the push).
# Before each step the base moves its centre of gravity over the stance sole (shift; the soles
# are 5 cm wide, so to within a centimetre) and after it back between the soles. Slow:
# with the legs' damping (150 N m s/rad) the G1's ankles (35 N m) turn at most 0.23 rad/s, so
# shift_time 1.4 s (1.0 s: the stance sole rolled onto its edge) and a 1.2 s swing. The soles
# land softly (touchdown_force, steadyarm.sim.gait): at rest 5 mm above the floor, then a 30 N
# push on a compliant leg; a stiff leg's landing took 217 N in 10 ms and rolled the robot over.
# The slip metric counts a landed sole from the shift back on: its largest (1.5 cm) is the
# landing sole's before it carries weight (the stance sole's is under 0.5 cm).
name: step-while-pushing
robot: g1
start_pose: push
task:
  kind: push-wall
  direction: [1, 0, 0]
  wall_distance: 0.08
  target_depth: 0.01
  push_force: 10.0
  ramp_time: 1.5
# task time [s]; foot 0 = left, 1 = right sole. The second shift also moves 6 cm forward: the
# right sole landed 10 cm ahead (the centre of gravity ends 1.8 cm behind its centre)
gait:
  - {foot: 1, start: 1.6, duration: 4.8, lift: 0.02, move: [0.1, 0, 0], shift: [0, 0.1377, 0],
     shift_time: 1.4, touchdown_force: 30.0}
  - {foot: 0, start: 6.4, duration: 4.8, lift: 0.02, move: [0.1, 0, 0], shift: [0.06, -0.145, 0],
     shift_time: 1.4, touchdown_force: 30.0}
friction: 0.6
min_normal_force: 15.0
duration: 11.9
settle_time: 0.5
seed: 0
limiter: {enabled: true, limit_fraction: 0.85, projection: task, observer: momentum}
