# Cabinet drawer with a horizontal lever handle on its front: a 12 cm bar along the drawer front,
# pivoting at its right end about the pull axis (like a door lever), that must be LIFTED (turned
# up, against its own weight) past 20 degrees to pull the latch hook; a spring returns it. Unlike
# drawer.yaml, the lever is mounted on the drawer and moves with it (opening_first): the robot
# grasps the lever near its free end, and no drawer weight is lifted. Mechanism frame: at the
# drawer's front face, at the lever's height, in the middle of the drawer.
description: Drawer with a horizontal lever handle lifted (turned up) to unlatch, then pulled out.
position: [0.84, 0.0, 0.35]
yaw_deg: 0.0
order: opening_first
opening:            # the slide: positive = drawer comes toward the robot (-x)
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.35
  damping: 5.0      # N s/m
  friction: 2.0     # N
panel:              # drawer box 0.4 m deep x 0.4 m wide x 0.15 m high, 2 kg, behind its front
  size: [0.4, 0.4, 0.15]
  offset: [0.2, 0.0, -0.03]
  mass: 2.0
  color: [0.72, 0.58, 0.42, 1.0]
handle:             # lever pivot 4 cm in front of the drawer, 10 cm right of its middle; axis
  type: revolute    # along x: positive = free end (+y of the pivot) lifted (x x (+y) = +z)
  origin: [-0.04, -0.10, 0.0]
  axis: [1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.5
  damping: 0.02
  friction: 0.02
  spring_stiffness: 0.8   # N m/rad
  spring_rest: -0.11      # preload 0.09 N m (+0.11 N m weight); at 20 deg 0.37 N m (+0.10 N m
                          # weight, +0.02 friction) = 4.9 N at the grip
handle_body:        # 12 cm bar, 200 g, extending toward +y from the pivot
  size: [0.02, 0.12, 0.02]
  offset: [0.0, 0.055, 0.0]
  mass: 0.2
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.35   # rad (20 deg)
  play: 0.002
  relatch_below: 0.01
grasp:
  grip: [0.0, 0.10, 0.0]    # 10 cm from the pivot, in the middle of the drawer front
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.15        # m of drawer travel
frame:              # cabinet carcass
  size: [0.45, 0.5, 0.25]
  offset: [0.24, 0.0, -0.03]
  color: [0.4, 0.4, 0.4, 1.0]
