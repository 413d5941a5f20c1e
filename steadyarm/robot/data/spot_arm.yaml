# Spot with arm (mesh-free MJCF derived from MuJoCo Menagerie, see spot_arm/NOTICE.md).
feet:
  # the foot geoms are spheres r = 0.036 at (0, 0, -0.3365) in the lower legs
  - {frame: fl_lleg, offset: [0, 0, -0.3365], radius: 0.036}
  - {frame: fr_lleg, offset: [0, 0, -0.3365], radius: 0.036}
  - {frame: hl_lleg, offset: [0, 0, -0.3365], radius: 0.036}
  - {frame: hr_lleg, offset: [0, 0, -0.3365], radius: 0.036}
arm_joints: [arm_sh0, arm_sh1, arm_el0, arm_el1, arm_wr0, arm_wr1]
end_effector: {frame: ee}   # MJCF site between the jaws, 0.2 m along arm_link_wr1's x
torque_limits:
  # The MJCF's +-1000 N m are not the arm's. Spot SDK joint-control docs: gear ratio x motor
  # torque, SH0 about 101 x 0.89 = 90 N m; EL1, WR0, WR1 about 101 x 0.23 = 23 N m. SH1 and EL0
  # are driven as a coupled pair; we give each the SH0 figure (90 N m), an upper bound.
  arm_sh0: 90.0
  arm_sh1: 90.0
  arm_el0: 90.0
  arm_el1: 23.0
  arm_wr0: 23.0
  arm_wr1: 23.0
poses:
  home:   # the MJCF's "home" keyframe: standing, arm stowed
    base: [0, 0, 0.4635, 0, 0, 0, 1]   # on the ground (Robot.put_on_ground)
    joints: {fl_hy: 1.04, fl_kn: -1.8, fr_hy: 1.04, fr_kn: -1.8, hl_hy: 1.04, hl_kn: -1.8,
             hr_hy: 1.04, hr_kn: -1.8, arm_sh1: -3.14, arm_el0: 3.06}
  reach:  # standing, arm forward with the gripper level in front of the body
    base: [0, 0, 0.4635, 0, 0, 0, 1]   # on the ground (Robot.put_on_ground)
    joints: {fl_hy: 1.04, fl_kn: -1.8, fr_hy: 1.04, fr_kn: -1.8, hl_hy: 1.04, hl_kn: -1.8,
             hr_hy: 1.04, hr_kn: -1.8, arm_sh1: -1.2, arm_el0: 1.9, arm_wr0: -0.7}
default_pose: reach
# Largest |external torque estimate| of the momentum observer in free motion (fast-swing,
# 1.25-2 Hz, 0.12-0.22 m, limiter on, measured 2026-12-16: 0.24 N m on SH0): no derived contact
# level goes below 3 x this (README "Contact detection levels").
observer_noise: 0.25
