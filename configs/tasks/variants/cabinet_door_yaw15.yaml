# Left-hand cabinet door (hinge on the cabinet's left) in a cabinet standing to the robot's left
# and turned +15 degrees about the vertical (yaw_deg), so that its front faces the robot: the
# front normal points 15 degrees to the robot's right of straight back, and every direction of the
# mechanism (hinge swing, lever lift) is turned with it in the base frame. Otherwise as
# cabinet_door.yaml: opened by pulling, a lever LIFTED past 17 degrees unlatches, a spring returns
# it (a softer, more preloaded spring: see handle). Mechanism frame: on the hinge axis, at the
# lever's height; the grip sits at 0.77 m from the base, 15 degrees to its left.
description: Left-hand cabinet door turned +15 deg to face the robot from its left; lever lifted.
position: [0.747, 0.614, 0.40]
yaw_deg: 15.0
order: opening_first
opening:            # the hinge: positive = free edge swings toward the robot ((-z) x (-y) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, -1.0]
  lower: 0.0
  upper: 1.4
  damping: 1.0      # N m s/rad
  friction: 0.5     # N m (1.2 N at the grip, 0.42 m from the hinge)
panel:              # 0.45 m x 0.7 m x 2 cm door, 3 kg, hanging toward -y from the hinge
  size: [0.02, 0.45, 0.7]
  offset: [0.01, -0.225, 0.0]
  mass: 3.0
  color: [0.7, 0.55, 0.4, 1.0]
handle:             # lever pivot 3 cm in front of the door, 5 cm from its free edge; axis along y
  type: revolute    # positive = grip (in front of the pivot) lifted (y x (-x) = +z)
  origin: [-0.03, -0.40, 0.0]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 0.35
  damping: 0.02
  friction: 0.02
  spring_stiffness: 0.5   # N m/rad: softer than cabinet_door's but with a larger preload, so that
  spring_rest: -0.4       # the lever returns in time in this arm pose; 0.2 N m preload;
                          # 0.35 N m (+0.06 N m weight, +0.02 friction) = 5.4 N at 17 deg
handle_body:        # 9 cm lever, 150 g, sticking out toward the robot
  size: [0.09, 0.025, 0.015]
  offset: [-0.045, 0.0, 0.0]
  mass: 0.15
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.30   # rad (17 deg)
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [-0.08, 0.0, 0.0]   # end of the lever
  approach: [1.0, 0.0, 0.0] # in the mechanism frame: the tool is turned by yaw_deg too
  tool_x: [0.0, 0.0, -1.0]
target: 0.45        # rad of door opening
frame:              # cabinet carcass side and front
  size: [0.03, 0.5, 0.8]
  offset: [0.03, -0.225, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
