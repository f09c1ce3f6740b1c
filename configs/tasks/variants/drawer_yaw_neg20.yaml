# Cabinet drawer in front of the robot, turned -20 degrees about the vertical (yaw_deg): its front
# looks 20 degrees to the robot's left, so it slides out obliquely, along (-0.94, +0.34, 0) in the
# base frame, and the tool (approach in the mechanism frame) points 20 degrees off the line from
# the base. Otherwise as drawer.yaml: it must be LIFTED about 1 cm on its runners (over a detent)
# before it can be pulled out; the lift joint is proximal (handle_first) and a spring carries most
# of the weight (22.6 N). Mechanism frame: at the drawer's front face, at the front handle's height;
# the grip goes from (0.80, -0.03) to (0.66, 0.02) m in the base frame.
description: Drawer turned -20 deg (slides out obliquely, to the left); lifted over a detent to unlatch.
position: [0.838, -0.044, 0.35]
yaw_deg: -20.0
order: handle_first
handle:             # lift of the drawer on its runners; positive = up (vertical, unaffected by yaw)
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 0.02
  damping: 5.0      # N s/m
  friction: 0.5     # N
  spring_stiffness: 300.0   # N/m
  spring_rest: 0.068        # 20.4 N up at 0 (net 2.2 N down), 17.4 N at 1 cm (net 5.2 N down)
handle_body:        # runner carriage, 0.3 kg
  size: [0.42, 0.44, 0.01]
  offset: [0.21, 0.0, -0.08]
  mass: 0.3
  color: [0.55, 0.55, 0.55, 1.0]
opening:            # the slide: positive = drawer comes out (-x of the mechanism frame)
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
latch:
  threshold: 0.010  # m of lift
  play: 0.002
  relatch_below: 0.01
grasp:
  grip: [-0.04, 0.0, 0.0]   # front handle bar, 4 cm in front of the drawer
  approach: [1.0, 0.0, 0.0] # in the mechanism frame: the tool is turned by yaw_deg too
  tool_x: [0.0, 0.0, -1.0]
target: 0.15        # m of drawer travel
frame:              # cabinet carcass
  size: [0.45, 0.5, 0.25]
  offset: [0.24, 0.0, -0.03]
  color: [0.4, 0.4, 0.4, 1.0]
