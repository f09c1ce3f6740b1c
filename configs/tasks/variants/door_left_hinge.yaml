# Left-hand room door (hinge on the robot's LEFT, +y): the mirror image of door.yaml. Opened by
# pulling, with a lever handle that must be turned down past 26 degrees to unlatch; a spring
# returns it. The leaf hangs toward -y from the hinge, so the hinge axis and the lever axis are
# mirrored too. Mechanism frame: on the hinge axis at handle height.
description: Left-hand room door (mirror of door), lever turned down to unlatch; opens by pulling.
position: [0.82, 0.62, 0.45]
yaw_deg: 0.0
order: opening_first
opening:            # the hinge: positive = door swings toward the robot ((-z) x (-y) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, -1.0]
  lower: 0.0
  upper: 1.4
  damping: 1.0      # N m s/rad
  friction: 0.5     # N m (0.8 N at the grip, 0.62 m from the hinge)
panel:              # 0.8 m x 2.0 m x 4 cm leaf, 15 kg, toward -y from the hinge
  size: [0.04, 0.8, 2.0]
  offset: [0.02, -0.4, 0.0]
  mass: 15.0
  color: [0.75, 0.6, 0.4, 1.0]
handle:             # lever pivot on the leaf, 7 cm in front of it, 8 cm from the free edge;
  type: revolute    # the lever points back toward the hinge (+y); positive = grip turned down
  origin: [-0.07, -0.72, 0.0]
  axis: [-1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.6
  damping: 0.02
  friction: 0.02
  spring_stiffness: 0.8   # N m/rad
  spring_rest: -0.3       # preload 0.24 N m; 0.6 N m (-0.15 N m weight) = 4.5 N at 26 deg
handle_body:        # 13 cm lever, 300 g
  size: [0.02, 0.13, 0.02]
  offset: [0.0, 0.055, 0.0]
  mass: 0.3
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.45   # rad (26 deg)
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, 0.10, 0.0]    # 10 cm from the pivot, toward the hinge
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.3         # rad of door opening
frame:              # door frame
  size: [0.05, 1.0, 2.1]
  offset: [0.045, -0.4, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
