# Horizontal cabinet door (flap) hinged along its top edge; pulled out and up, gravity closes it.
# A bolt knob near the bottom edge slides SIDEWAYS (toward +y) past 1 cm to free the latch; a
# spring returns it. Mechanism frame: on the hinge axis at the flap's top edge.
description: Top-hinged cabinet flap with a sideways-sliding bolt; opens by pulling out and up.
position: [0.79, 0.0, 0.75]
yaw_deg: 0.0
order: opening_first
opening:            # the top hinge: positive = bottom edge swings toward the robot and up
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 1.4
  damping: 0.3      # N m s/rad
  friction: 0.2     # N m
panel:              # 0.5 m wide x 0.35 m high x 1.8 cm flap, 1.5 kg, hanging below the hinge
  size: [0.018, 0.5, 0.35]
  offset: [0.009, 0.0, -0.175]
  mass: 1.5
  color: [0.72, 0.58, 0.42, 1.0]
handle:             # bolt knob 4 cm in front of the flap, 30 cm below the hinge; positive = +y
  type: prismatic
  origin: [-0.04, 0.0, -0.30]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 0.015
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 300.0   # N/m
  spring_rest: -0.01        # preload 3 N; 6 N at 1 cm
handle_body:        # 3 cm knob, 50 g
  size: [0.03, 0.03, 0.03]
  offset: [0.0, 0.0, 0.0]
  mass: 0.05
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.010  # m of bolt travel
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.4         # rad of flap opening
frame:              # wall-cabinet front
  size: [0.03, 0.6, 0.45]
  offset: [0.035, 0.0, -0.18]
  color: [0.4, 0.4, 0.4, 1.0]
