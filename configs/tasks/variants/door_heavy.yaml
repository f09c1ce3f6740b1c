# Heavy right-hand room door (hinge on the robot's right, -y), opened by pulling: a 35 kg solid
# leaf on stiff hinges (twice door.yaml's damping, 2.4x its friction) and a lever handle with a
# stiffer return spring, turned down past 26 degrees to unlatch. Both forces stay inside the
# tests' budget (8 N to unlatch, 6 N to open) but near its top. Mechanism frame: on the hinge axis
# at handle height.
description: Heavy right-hand room door, stiff hinges and a stiff lever turned down; opens by pulling.
position: [0.82, -0.62, 0.45]
yaw_deg: 0.0
order: opening_first
opening:            # the hinge: positive = door swings toward the robot (z x (+y) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 1.4
  damping: 2.0      # N m s/rad (0.5 N at the grip at 0.1 m/s)
  friction: 1.2     # N m (1.9 N at the grip, 0.62 m from the hinge)
panel:              # 0.85 m x 2.0 m x 5 cm solid leaf, 35 kg (8.5 kg m^2 about the hinge)
  size: [0.05, 0.85, 2.0]
  offset: [0.025, 0.425, 0.0]
  mass: 35.0
  color: [0.55, 0.4, 0.25, 1.0]
handle:             # lever pivot on the leaf, 7 cm in front of it; positive = grip turned down
  type: revolute
  origin: [-0.07, 0.72, 0.0]
  axis: [1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.6
  damping: 0.05
  friction: 0.05
  spring_stiffness: 1.1   # N m/rad
  spring_rest: -0.2       # preload 0.22 N m; 0.72 N m (-0.17 weight, +0.05 friction) = 6.0 N at 26 deg
handle_body:        # 13 cm solid lever, 350 g
  size: [0.022, 0.13, 0.022]
  offset: [0.0, -0.055, 0.0]
  mass: 0.35
  color: [0.7, 0.65, 0.5, 1.0]
latch:
  threshold: 0.45   # rad (26 deg)
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, -0.10, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.3         # rad of door opening
frame:
  size: [0.06, 1.05, 2.1]
  offset: [0.05, 0.425, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
