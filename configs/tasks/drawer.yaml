# Cabinet drawer that must be LIFTED about 1 cm on its runners (over a detent) before it can be
# pulled out toward the robot. The lift joint is proximal (handle_first): it lifts the runner
# carriage and the drawer; a spring carries most of their weight (22.6 N), so lifting needs a few N.
# Mechanism frame: at the drawer's front face, at the front handle's height.
description: Cabinet drawer lifted over a detent to unlatch, then pulled out.
position: [0.84, 0.0, 0.35]
yaw_deg: 0.0
order: handle_first
handle:             # lift of the drawer on its runners; positive = up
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
latch:
  threshold: 0.010  # m of lift
  play: 0.002
  relatch_below: 0.01
grasp:
  grip: [-0.04, 0.0, 0.0]   # front handle bar, 4 cm in front of the drawer
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.15        # m of drawer travel
frame:              # cabinet carcass
  size: [0.45, 0.5, 0.25]
  offset: [0.24, 0.0, -0.03]
  color: [0.4, 0.4, 0.4, 1.0]
