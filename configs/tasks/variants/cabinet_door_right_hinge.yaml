# Right-hand cabinet door (hinge on the robot's RIGHT, -y): the mirror image of cabinet_door.yaml
# (the worked example of docs/task_schema.md). Opened by pulling. A lever on the door, pivoting
# about a horizontal axis parallel to the door face, must be LIFTED past 17 degrees to unlatch; a
# spring returns it. Mechanism frame: on the hinge axis, at the lever's height.
description: Right-hand cabinet door (mirror of cabinet_door), lever lifted to unlatch; opens by pulling.
position: [0.86, -0.40, 0.40]
yaw_deg: 0.0
order: opening_first
opening:            # the hinge: positive = free edge swings toward the robot (z x (+y) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 1.4
  damping: 1.0      # N m s/rad
  friction: 0.5     # N m (1.2 N at the grip, 0.42 m from the hinge)
panel:              # 0.45 m x 0.7 m x 2 cm door, 3 kg, toward +y from the hinge
  size: [0.02, 0.45, 0.7]
  offset: [0.01, 0.225, 0.0]
  mass: 3.0
  color: [0.7, 0.55, 0.4, 1.0]
handle:             # lever pivot 3 cm in front of the door, 5 cm from its free edge; axis along y
  type: revolute    # positive = grip (in front of the pivot) lifted (y x (-x) = +z)
  origin: [-0.03, 0.40, 0.0]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 0.4
  damping: 0.02
  friction: 0.02
  spring_stiffness: 0.8   # N m/rad
  spring_rest: -0.15      # 0.12 N m preload; 0.36 N m (+0.06 N m weight) = 5.3 N at 17 deg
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
  grip: [-0.08, 0.0, 0.0]   # end of the lever, 8 cm in front of its pivot
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.45        # rad of door opening
frame:              # cabinet carcass side and front
  size: [0.03, 0.5, 0.8]
  offset: [0.03, 0.225, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
