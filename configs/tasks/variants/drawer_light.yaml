# Light cabinet drawer (an empty 0.6 kg box on a 0.2 kg runner carriage) that must be LIFTED about
# 1 cm on its runners (over a detent) before it can be pulled out toward the robot; low slide
# friction. As in drawer.yaml the lift joint is proximal (handle_first) and a spring carries most
# of the weight (7.8 N), here a softer one. A light drawer accelerates quickly: the learner must
# not overshoot. Mechanism frame: at the drawer's front face, at the front handle's height.
description: Light drawer (0.8 kg, low friction) lifted over a detent to unlatch, then pulled out.
position: [0.84, 0.0, 0.35]
yaw_deg: 0.0
order: handle_first
handle:             # lift of the drawer on its runners; positive = up
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 0.02
  damping: 3.0      # N s/m
  friction: 0.5     # N
  spring_stiffness: 200.0   # N/m
  spring_rest: 0.028        # 5.6 N up at 0 (net 2.2 N down), 3.6 N at 1 cm (net 4.2 N down)
handle_body:        # runner carriage, 0.2 kg
  size: [0.42, 0.44, 0.01]
  offset: [0.21, 0.0, -0.08]
  mass: 0.2
  color: [0.55, 0.55, 0.55, 1.0]
opening:            # the slide: positive = drawer comes toward the robot (-x)
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  lower: 0.0
  upper: 0.35
  damping: 2.0      # N s/m
  friction: 1.0     # N
panel:              # drawer box 0.4 m deep x 0.4 m wide x 0.15 m high, 0.6 kg (thin walls, empty)
  size: [0.4, 0.4, 0.15]
  offset: [0.2, 0.0, -0.03]
  mass: 0.6
  color: [0.85, 0.75, 0.6, 1.0]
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
