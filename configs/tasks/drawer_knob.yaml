# Cabinet drawer locked by a cam latch behind its round front knob: the knob must be TWISTED
# (clockwise as the robot sees it) past 23 degrees before the drawer can be pulled out toward
# the robot. The knob turns about the axis the tool points along and the grip sits on it: only a
# tool torque unlatches it (learn_torques). Mechanism frame: at the drawer's front face, at the
# knob's height.
description: Cabinet drawer with a round knob twisted to unlatch (a torque), then pulled out.
position: [0.80, 0.05, 0.38]
yaw_deg: 0.0
order: opening_first
learn_torques: true
opening:            # the slide: positive = drawer comes toward the robot (-x)
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.35
  damping: 5.0      # N s/m
  friction: 2.0     # N
panel:              # drawer box 0.4 m deep x 0.45 m wide x 0.18 m high, 2.5 kg, behind its front
  size: [0.4, 0.45, 0.18]
  offset: [0.2, 0.0, 0.0]
  mass: 2.5
  color: [0.72, 0.58, 0.42, 1.0]
handle:             # knob spindle on the drawer front; axis +x (away from the robot):
  type: revolute    # positive = clockwise as the robot sees it
  origin: [-0.03, 0.0, 0.0]
  axis: [1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.7
  damping: 0.02     # N m s/rad
  friction: 0.03    # N m
  spring_stiffness: 0.4   # N m/rad
  spring_rest: -0.2       # preload 0.08 N m; 0.24 N m at the 0.4 rad threshold
handle_body:        # the knob: 4.5 cm across, 3 cm deep, 80 g
  size: [0.03, 0.045, 0.045]
  offset: [-0.015, 0.0, 0.0]
  mass: 0.08
  color: [0.3, 0.3, 0.35, 1.0]
latch:
  threshold: 0.4    # rad (23 deg)
  play: 0.002
  relatch_below: 0.01
grasp:              # on the knob's face, on its axis
  grip: [-0.03, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.15        # m of drawer travel
frame:              # cabinet carcass
  size: [0.45, 0.5, 0.25]
  offset: [0.24, 0.0, 0.0]
  color: [0.4, 0.4, 0.4, 1.0]
