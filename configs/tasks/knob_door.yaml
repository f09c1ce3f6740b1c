# Right-hand room door (hinge on the robot's right) with a round KNOB that must be twisted past
# 29 degrees to unlatch; opens by pulling. The knob turns about the axis the tool points along,
# and the grip sits on that axis: turning it moves the grip point not at all, so no force can
# unlatch it; only a tool torque about the approach axis can (learn_torques). Mechanism frame: on
# the hinge axis at knob height.
description: Right-hand room door with a round knob twisted to unlatch (a torque); opens by pulling.
position: [0.82, -0.62, 0.45]
yaw_deg: 0.0
order: opening_first
learn_torques: true
opening:            # the hinge: positive = door swings toward the robot
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 1.4
  damping: 1.0      # N m s/rad
  friction: 0.5     # N m
panel:              # 0.8 m x 2.0 m x 4 cm leaf, 15 kg
  size: [0.04, 0.8, 2.0]
  offset: [0.02, 0.4, 0.0]
  mass: 15.0
  color: [0.75, 0.6, 0.4, 1.0]
handle:             # knob spindle 4 cm in front of the leaf, 8 cm from its free edge; axis = -x
  type: revolute    # (toward the robot: positive = turned counter-clockwise as the robot sees it)
  origin: [-0.04, 0.72, 0.0]
  axis: [-1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.9
  damping: 0.02     # N m s/rad
  friction: 0.02    # N m
  spring_stiffness: 0.3   # N m/rad
  spring_rest: -0.3       # preload 0.09 N m; 0.24 N m at the 0.5 rad threshold
handle_body:        # the knob: 5.5 cm across, 3 cm deep, 0.1 kg (a box: visuals only)
  size: [0.03, 0.055, 0.055]
  offset: [-0.015, 0.0, 0.0]
  mass: 0.1
  color: [0.8, 0.7, 0.3, 1.0]
latch:
  threshold: 0.5    # rad (29 deg)
  play: 0.003
  relatch_below: 0.02
grasp:              # on the knob's face, on its axis
  grip: [-0.03, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.3         # rad of door opening
frame:
  size: [0.05, 1.0, 2.1]
  offset: [0.045, 0.4, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
