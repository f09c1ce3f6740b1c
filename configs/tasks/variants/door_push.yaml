# Right-hand room door (hinge on the robot's right, -y) that opens by PUSHING: the leaf swings
# away from the robot (+x), unlike door.yaml which is pulled. A lever handle on the robot's side
# must be turned down past 26 degrees to unlatch; a spring returns it. The grip moves away from
# the base while the door opens, so the mechanism sits closer than door.yaml and the target is
# smaller. Mechanism frame: on the hinge axis at handle height (the leaf's robot-side face).
description: Right-hand room door opened by pushing (away from the robot); lever turned down to unlatch.
position: [0.70, -0.62, 0.45]
yaw_deg: 0.0
order: opening_first
opening:            # the hinge: positive = door swings away from the robot ((-z) x (+y) = +x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, -1.0]
  lower: 0.0
  upper: 1.4
  damping: 1.0      # N m s/rad
  friction: 0.5     # N m (0.8 N at the grip, 0.62 m from the hinge)
panel:              # 0.8 m x 2.0 m x 4 cm leaf, 15 kg, toward +y and behind the frame's face
  size: [0.04, 0.8, 2.0]
  offset: [0.02, 0.4, 0.0]
  mass: 15.0
  color: [0.75, 0.6, 0.4, 1.0]
handle:             # lever pivot on the leaf, 7 cm in front of it; positive = grip turned down
  type: revolute
  origin: [-0.07, 0.72, 0.0]
  axis: [1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.6
  damping: 0.02
  friction: 0.02
  spring_stiffness: 0.8   # N m/rad
  spring_rest: -0.3       # preload 0.24 N m; 0.6 N m (-0.15 N m weight) = 4.5 N at 26 deg
handle_body:        # 13 cm lever, 300 g, pointing toward the hinge
  size: [0.02, 0.13, 0.02]
  offset: [0.0, -0.055, 0.0]
  mass: 0.3
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.45   # rad (26 deg)
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, -0.10, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.25        # rad of door opening (the grip moves 0.15 m away from the robot)
frame:              # door frame
  size: [0.05, 1.0, 2.1]
  offset: [0.065, 0.4, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
