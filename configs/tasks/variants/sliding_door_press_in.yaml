# Tall cabinet sliding door that slides sideways toward the robot's left (+y), like
# sliding_door.yaml, but heavier (5 kg) and with a flush push-latch: a button on the door face must
# be PRESSED IN (away from the robot, along the tool's approach axis) by 8 mm to free the door; a
# spring returns it. The press-in motion is orthogonal to the sliding. Mechanism frame: on the
# door's front face, at the button's height and closed y position.
description: Tall sliding door with a flush push-button pressed in to unlatch; slides to the left.
position: [0.76, -0.10, 0.40]
yaw_deg: 0.0
order: opening_first
opening:            # the runners: positive = door slides toward +y (robot's left)
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 0.4
  damping: 6.0      # N s/m
  friction: 2.5     # N
panel:              # 0.55 m x 1.0 m x 2 cm panel, 5 kg; the button sits 5 cm from its -y edge
  size: [0.02, 0.55, 1.0]
  offset: [0.01, 0.225, 0.1]
  mass: 5.0
  color: [0.6, 0.65, 0.7, 1.0]
handle:             # button on a slide along x, 2 cm in front of the panel; positive = in (+x)
  type: prismatic
  origin: [-0.02, 0.0, 0.0]
  axis: [1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.012
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 300.0   # N/m
  spring_rest: -0.01        # preload 3 N against the rest stop; 5.4 N (+0.3 N friction) at 8 mm
handle_body:        # 3 cm button, 40 g (no weight along its axis)
  size: [0.02, 0.03, 0.03]
  offset: [0.0, 0.0, 0.0]
  mass: 0.04
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.008  # m of button travel
  play: 0.002
  relatch_below: 0.01
grasp:
  grip: [0.0, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.2         # m of sliding
frame:              # cabinet front rail
  size: [0.03, 1.1, 1.1]
  offset: [0.04, 0.225, 0.1]
  color: [0.4, 0.4, 0.4, 1.0]
