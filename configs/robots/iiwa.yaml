# KUKA LBR iiwa 14 R820, the LWR4's successor: the description that ships with PyBullet (its
# geometry is the iiwa 14 R820's), with the data sheet's torque and speed limits in place of the
# URDF's placeholders (300 N m and 10 rad/s on every joint). Every key: docs/robot_schema.md.
description: KUKA LBR iiwa 14 R820, 7 DOF (PyBullet's kuka_iiwa/model.urdf, data-sheet limits)
urdf: pybullet_data:kuka_iiwa/model.urdf
base_link: lbr_iiwa_link_0
tool_link: lbr_iiwa_link_7   # the flange
limits:
  effort: [320, 320, 176, 176, 110, 40, 40]                     # N m, data sheet
  velocity: [1.4835, 1.4835, 1.7453, 1.309, 2.2689, 2.3562, 2.3562]  # 85 85 100 75 130 135 135 deg/s
rest_pose: [0.0, 0.5, 0.0, -1.6, 0.0, -0.53, 0.0]   # rad: the grasp search's first IK seed
# Inner loop (1), N m s/rad: D is the LWR4's scaled joint by joint by the ratio of the two arms'
# speed limits (v_LWR4 / v_iiwa), so that a torque drives each joint to the same fraction of its
# limit on both arms and the torque cap of torque tasks (0.9 min D v) stays 0.87 N m; the speed
# guard resists twice the LWR4's torque at each joint's limit, which the wrists' armature makes
# settle (guard + D below I / dt). docs/robot_schema.md.
joint_damping: [2.588, 2.588, 1.28, 1.707, 0.785, 0.409, 0.055]
torque_joint_damping: [2.588, 2.588, 1.28, 1.707, 0.785, 0.409, 0.681]
speed_guard_damping: [34.51, 34.51, 17.07, 22.75, 10.46, 5.45, 5.63]
armature: [0.0, 0.0, 0.0, 0.0, 0.015, 0.015, 0.015]   # kg m^2: the wrist motors' share
