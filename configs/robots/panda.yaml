# Franka Emika Panda: the description that ships with PyBullet, its position limits narrowed to
# the data sheet's (the URDF's <safety_controller> soft limits; its <limit>s are wider), the hand's
# two fingers held closed, the tool point between the fingertips. Every key: docs/robot_schema.md.
description: Franka Emika Panda, 7 DOF (PyBullet's franka_panda/panda.urdf, soft limits, fingers held)
urdf: pybullet_data:franka_panda/panda.urdf
base_link: panda_link0
base_position: [0.1, 0.0, -0.35]   # mounted 0.35 m lower and 0.1 m nearer than the LWR4 (docs/robot_schema.md)
tool_link: panda_grasptarget   # between the fingertips, 0.105 m beyond the hand
hold_joints: [panda_finger_joint1, panda_finger_joint2]
# The URDF's inertia tensors are placeholders (0.1 kg m^2 on every link: the wrist turned 0.6 kg m^2,
# some 150x the LWR4's and iiwa's); PyBullet computes them from each link's mass and collision mesh.
inertia: collision
limits:
  lower: [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
  upper: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
rest_pose: [-1.116, 0.652, 1.719, -1.229, -1.51, 2.642, -1.608]
# Inner loop (1), N m s/rad. Torque tasks: the LWR4's values scaled joint by joint by the ratio
# of the two arms' speed limits (v_LWR4 / v_Panda): the torque cap (0.9 min D v) stays 0.87 N m.
# Force tasks: half the LWR4's on joints 1-6: at this mount the grasp turns the tool with elbow and
# wrist together (the cabinet lever's damping at the grip, 324 N s/m at the LWR4's values, the
# LWR4's own 89). The guard resists twice the LWR4's torque at each joint's limit, which the wrists'
# armature makes settle (guard + D below I / dt). docs/robot_schema.md.
joint_damping: [1.0, 1.0, 0.5, 0.5, 0.25, 0.15, 0.04]
torque_joint_damping: [1.765, 1.765, 1.027, 1.027, 0.682, 0.369, 0.615]
speed_guard_damping: [26.09, 26.09, 15.45, 15.45, 10.53, 5.65, 5.12]
armature: [0.0, 0.0, 0.0, 0.0, 0.015, 0.015, 0.015]   # kg m^2: the wrist motors' share
ik_seeds:
  flip_joints: []
