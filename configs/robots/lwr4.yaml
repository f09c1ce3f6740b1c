# KUKA LWR4 (the paper's arm): torchdoor's own description from data-sheet numbers
# (scripts/make_lwr4_urdf.py writes urdf/lwr4.urdf). Every key: docs/robot_schema.md.
description: KUKA LWR4, 7 DOF, data-sheet limits (the paper's arm)
urdf: lwr4.urdf
base_link: lwr4_link_0
tool_link: lwr4_tool       # the flange
rest_pose: [0.0, -0.5, 0.0, 1.6, 0.0, 0.53, 0.0]   # rad: the grasp search's first IK seed
# inner loop (1): D per joint, N m s/rad. The URDF's last link is a 0.11 kg flange
# (8.8e-5 kg m^2 about its axis): damped explicitly it needs the motor's armature below.
joint_damping: [2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.04]
torque_joint_damping: [2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.5]   # tasks that learn torques
speed_guard_damping: [10.0, 10.0, 5.0, 5.0, 2.5, 1.5, 2.0]  # N m s/rad on the excess speed
armature: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.005]            # kg m^2: the wrist motor's share
