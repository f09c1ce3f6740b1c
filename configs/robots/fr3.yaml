# Franka Research 3 (FR3): franky-sim's URDF (urdf/fr3/, Apache-2.0: its collision meshes, real
# inertias), the data sheet's joint limits (libfranka's FR3 specification; the URDF's are wider),
# speed and torque limits as the URDF and the data sheet state them, the hand's fingers held
# closed, the tool point at the hand's TCP. Mounted as the Panda (its kinematics are the Panda's
# but for joint 6's range); the inner-loop damping, guard and armature are the Panda's.
# Every key: docs/robot_schema.md.
description: Franka Research 3, 7 DOF (franky-sim's fr3.urdf, data-sheet limits, fingers held)
urdf: fr3/fr3.urdf
base_link: base
base_position: [0.1, 0.0, -0.35]   # as the Panda (docs/robot_schema.md)
tool_link: fr3_hand_tcp   # 0.1034 m beyond the hand, between the fingertips
hold_joints: [fr3_finger_joint1, fr3_finger_joint2]
# As for the Panda, PyBullet computes the inertias from each link's mass and collision mesh (the
# URDF's are real but not aligned with the joints' axes, where the wrist's armature must add).
inertia: collision
limits:
  lower: [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159]
  upper: [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159]
  velocity: [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26]   # rad/s
  effort: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]      # N m
rest_pose: [-1.116, 0.652, 1.719, -1.229, -1.51, 2.642, -1.608]
joint_damping: [1.0, 1.0, 0.5, 0.5, 0.25, 0.15, 0.04]
torque_joint_damping: [1.765, 1.765, 1.027, 1.027, 0.682, 0.369, 0.615]
speed_guard_damping: [26.09, 26.09, 15.45, 15.45, 10.53, 5.65, 5.12]
armature: [0.0, 0.0, 0.0, 0.0, 0.015, 0.015, 0.015]   # kg m^2: the wrist motors' share
ik_seeds:
  flip_joints: []
