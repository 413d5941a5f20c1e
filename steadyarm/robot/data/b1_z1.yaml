# Unitree B1 with a Z1 arm, from example-robot-data (b1_description/urdf/b1-z1.urdf).
feet:
  # FL_foot etc. are the centres of the collision spheres (r = 0.04)
  - {frame: FL_foot, radius: 0.04}
  - {frame: FR_foot, radius: 0.04}
  - {frame: RL_foot, radius: 0.04}
  - {frame: RR_foot, radius: 0.04}
arm_joints: [joint1, joint2, joint3, joint4, joint5, joint6]
end_effector: {frame: gripperMover}
# torque_limits: the URDF's effort limits (joint2 60 N m, the others 30 N m)
poses:
  standing_arm_up:   # the SRDF's standing_with_arm_up
    base: [0, 0, 0.5277, 0, 0, 0, 1]   # on the ground (Robot.put_on_ground)
    joints: {FL_thigh_joint: 0.8, FL_calf_joint: -1.6, FR_thigh_joint: 0.8, FR_calf_joint: -1.6,
             RL_thigh_joint: 0.8, RL_calf_joint: -1.6, RR_thigh_joint: 0.8, RR_calf_joint: -1.6,
             joint2: 0.26178, joint3: -0.26178}
  reach:
    base: [0, 0, 0.5277, 0, 0, 0, 1]   # on the ground (Robot.put_on_ground)
    joints: {FL_thigh_joint: 0.8, FL_calf_joint: -1.6, FR_thigh_joint: 0.8, FR_calf_joint: -1.6,
             RL_thigh_joint: 0.8, RL_calf_joint: -1.6, RR_thigh_joint: 0.8, RR_calf_joint: -1.6,
             joint2: 1.2, joint3: -1.0, joint5: -0.2}
default_pose: reach
# Largest |external torque estimate| of the momentum observer in free motion per joint
# (fast-swing, 1.25-2 Hz, 0.12-0.22 m, limiter on, measured 2026-12-16); no derived contact level
# goes below 3 x this (README "Contact detection levels").
observer_noise: {joint1: 0.9, joint2: 1.8, joint3: 0.9, joint4: 1.0, joint5: 1.0, joint6: 1.05}
