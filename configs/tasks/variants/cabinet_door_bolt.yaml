# Left-hand cabinet door (hinge on the robot's left, +y), opened by pulling, as cabinet_door.yaml
# but latched by a sliding bolt instead of a lever: a knob near the free edge must be slid
# SIDEWAYS (horizontally, along the door face toward the hinge, +y) past 1 cm to withdraw the bolt
# from the carcass; a spring returns it. The knob sits only 2 cm in front of the door, so a pull
# along the opening direction has little component along the bolt. Mechanism frame: on the hinge
# axis, at the knob's height.
description: Left-hand cabinet door with a bolt knob slid sideways to unlatch; opens by pulling.
position: [0.81, 0.40, 0.40]
yaw_deg: 0.0
order: opening_first
opening:            # the hinge: positive = free edge swings toward the robot ((-z) x (-y) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, -1.0]
  lower: 0.0
  upper: 1.4
  damping: 1.0      # N m s/rad
  friction: 0.5     # N m (1.25 N at the grip, 0.40 m from the hinge)
panel:              # 0.45 m x 0.7 m x 2 cm door, 3 kg, hanging toward -y from the hinge
  size: [0.02, 0.45, 0.7]
  offset: [0.01, -0.225, 0.0]
  mass: 3.0
  color: [0.7, 0.55, 0.4, 1.0]
handle:             # bolt knob 2 cm in front of the door, 5 cm from its free edge; positive = +y
  type: prismatic
  origin: [-0.02, -0.40, 0.0]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 0.015
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 250.0   # N/m
  spring_rest: -0.012       # preload 3 N against the rest stop; 5.5 N (+0.3 N friction) at 1 cm
handle_body:        # 3 cm knob, 50 g
  size: [0.03, 0.03, 0.03]
  offset: [0.0, 0.0, 0.0]
  mass: 0.05
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.010  # m of bolt travel
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.45        # rad of door opening
frame:              # cabinet carcass side and front
  size: [0.03, 0.5, 0.8]
  offset: [0.03, -0.225, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
