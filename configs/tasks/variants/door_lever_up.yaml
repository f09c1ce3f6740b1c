# Right-hand room door (hinge on the robot's right, -y), opened by pulling, as door.yaml but with a
# lever that must be turned UP (lifted against its own weight, like a gate or thumb-latch lever)
# past 23 degrees to unlatch; a spring returns it down. Mechanism frame: on the hinge axis at
# handle height.
description: Right-hand room door with a lever turned up (lifted) to unlatch; opens by pulling.
position: [0.82, -0.62, 0.45]
yaw_deg: 0.0
order: opening_first
opening:            # the hinge: positive = door swings toward the robot (z x (+y) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 1.4
  damping: 1.0      # N m s/rad
  friction: 0.5     # N m (0.8 N at the grip, 0.62 m from the hinge)
panel:              # 0.8 m x 2.0 m x 4 cm leaf, 15 kg
  size: [0.04, 0.8, 2.0]
  offset: [0.02, 0.4, 0.0]
  mass: 15.0
  color: [0.75, 0.6, 0.4, 1.0]
handle:             # lever pivot on the leaf, 7 cm in front of it; the lever points toward the
  type: revolute    # hinge (-y); positive = grip turned up ((-x) x (-y) = +z)
  origin: [-0.07, 0.72, 0.0]
  axis: [-1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.55
  damping: 0.02
  friction: 0.02
  spring_stiffness: 0.6   # N m/rad
  spring_rest: -0.1       # preload 0.06 N m (+0.16 N m weight) holds it down; at 23 deg 0.3 N m
                          # (+0.15 N m weight, +0.02 friction) = 4.7 N at the grip
handle_body:        # 13 cm lever, 300 g
  size: [0.02, 0.13, 0.02]
  offset: [0.0, -0.055, 0.0]
  mass: 0.3
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.40   # rad (23 deg)
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, -0.10, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.3         # rad of door opening
frame:
  size: [0.05, 1.0, 2.1]
  offset: [0.045, 0.4, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
