# Unitree G1 humanoid (29 DoF), from example-robot-data (g1_description/urdf/g1_29dof_rev_1_0.urdf),
# its right arm. Each foot is a flat rectangular sole: the rectangle spanned by the URDF's four
# sole spheres (x -0.05 .. 0.12 m, y +-0.025 m at the heel, their bottoms 0.035 m below the
# ankle roll link), so the model and the simulation stand on the same soles.
feet:
  - {frame: left_ankle_roll_link, offset: [0.035, 0, -0.035], sole: {length: 0.17, width: 0.05}}
  - {frame: right_ankle_roll_link, offset: [0.035, 0, -0.035], sole: {length: 0.17, width: 0.05}}
arm_joints: [right_shoulder_pitch_joint, right_shoulder_roll_joint, right_shoulder_yaw_joint,
             right_elbow_joint, right_wrist_roll_joint, right_wrist_pitch_joint,
             right_wrist_yaw_joint]
end_effector: {frame: right_rubber_hand}
# torque_limits: the URDF's effort limits (shoulders and elbow 25 N m, wrists 5 N m)
poses:
  reach:   # knees bent, right hand forward at chest height, left arm out of the way
    base: [0, 0, 0.7634, 0, 0, 0, 1]   # soles on the ground (Robot.put_on_ground)
    joints: {left_hip_pitch_joint: -0.3, left_knee_joint: 0.6, left_ankle_pitch_joint: -0.3,
             right_hip_pitch_joint: -0.3, right_knee_joint: 0.6, right_ankle_pitch_joint: -0.3,
             right_shoulder_pitch_joint: -0.6, right_elbow_joint: 1.2,
             left_shoulder_roll_joint: 0.3, left_elbow_joint: 1.0}
  push:    # the same stance, the right arm bent at the elbow (81 deg between upper arm and
           # forearm; 161 deg in `reach`), hand at 0.93 m: a wall 8 cm ahead is in reach with the
           # elbow still bent. From `reach` (shoulder to hand 0.413 of 0.419 m) the hand rides up
           # the wall until the arm is straight, a strut the impedance cannot push through.
    base: [0, 0, 0.7634, 0, 0, 0, 1]
    joints: {left_hip_pitch_joint: -0.3, left_knee_joint: 0.6, left_ankle_pitch_joint: -0.3,
             right_hip_pitch_joint: -0.3, right_knee_joint: 0.6, right_ankle_pitch_joint: -0.3,
             right_shoulder_pitch_joint: 0.0, right_elbow_joint: -0.3,
             left_shoulder_roll_joint: 0.3, left_elbow_joint: 1.0}
default_pose: reach
# Largest |external torque estimate| of the momentum observer in free motion (fast-swing,
# 1.25-2 Hz, 0.12-0.22 m, limiter on, on its soles, measured 2026-12-16) [N m]; no derived
# contact level is near 3 times it (levels 0.64 and 0.13 N m).
observer_noise: {right_shoulder_pitch_joint: 0.07, right_shoulder_roll_joint: 0.035,
                 right_shoulder_yaw_joint: 0.006, right_elbow_joint: 0.03,
                 right_wrist_roll_joint: 0.003, right_wrist_pitch_joint: 0.007,
                 right_wrist_yaw_joint: 0.001}
