# ANYmal B with a Kinova Jaco2 (j2s6s200) arm, from example-robot-data
# (anymal_b_simple_description/robots/anymal-kinova.urdf).
feet:
  # the collision spheres (r = 0.031) sit 0.02325 m above the FOOT frames
  - {frame: LF_FOOT, offset: [0, 0, 0.02325], radius: 0.031}
  - {frame: RF_FOOT, offset: [0, 0, 0.02325], radius: 0.031}
  - {frame: LH_FOOT, offset: [0, 0, 0.02325], radius: 0.031}
  - {frame: RH_FOOT, offset: [0, 0, 0.02325], radius: 0.031}
arm_joints: [j2s6s200_joint_1, j2s6s200_joint_2, j2s6s200_joint_3, j2s6s200_joint_4,
             j2s6s200_joint_5, j2s6s200_joint_6]
end_effector: {frame: j2s6s200_end_effector}
# torque_limits: the URDF's effort limits (40, 80, 40, 20, 20, 20 N m)
poses:
  standing_arm_up:   # the SRDF's standing_with_arm_up
    base: [0, 0, 0.4881, 0, 0, 0, 1]   # on the ground (Robot.put_on_ground)
    joints: {LF_HAA: -0.1, LF_HFE: 0.7, LF_KFE: -1.0, RF_HAA: 0.1, RF_HFE: 0.7, RF_KFE: -1.0,
             LH_HAA: -0.1, LH_HFE: -0.7, LH_KFE: 1.0, RH_HAA: 0.1, RH_HFE: -0.7, RH_KFE: 1.0,
             j2s6s200_joint_1: 4.71238898038469, j2s6s200_joint_2: 3.665191429188092,
             j2s6s200_joint_3: 1.0471975511965976, j2s6s200_joint_5: 2.0943951023931953}
default_pose: standing_arm_up
# Largest |external torque estimate| of the momentum observer in free motion (fast-swing,
# 1.25-2 Hz, 0.12-0.22 m, limiter on, measured 2026-12-16: 0.46 N m on joint 1): no derived
# contact level goes below 3 x this (README "Contact detection levels").
observer_noise: 0.5
