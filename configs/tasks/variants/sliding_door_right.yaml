# Cabinet sliding door that slides sideways toward the robot's RIGHT (-y): the mirror image of
# sliding_door.yaml's motion. A small latch knob on the door must be pushed DOWN past 1 cm to free
# the door (its weight helps); a spring returns it. Mechanism frame: on the door's front face, at
# the knob's height and closed y position.
description: Cabinet sliding door unlatched by pushing a small latch knob down; slides to the right.
position: [0.78, 0.10, 0.40]
yaw_deg: 0.0
order: opening_first
opening:            # the runners: positive = door slides toward -y (robot's right)
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, -1.0, 0.0]
  lower: 0.0
  upper: 0.35
  damping: 5.0      # N s/m
  friction: 2.0     # N
panel:              # 0.5 m x 0.6 m x 1.8 cm panel, 3 kg; the knob sits 5 cm from its +y edge
  size: [0.018, 0.5, 0.6]
  offset: [0.009, -0.2, -0.05]
  mass: 3.0
  color: [0.72, 0.58, 0.42, 1.0]
handle:             # latch knob on a vertical slide, 3 cm in front of the panel; positive = down
  type: prismatic
  origin: [-0.03, 0.0, 0.0]
  axis: [0.0, 0.0, -1.0]
  lower: 0.0
  upper: 0.015
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 300.0   # N/m
  spring_rest: -0.01        # preload 3 N; 6 N (-0.5 N weight, +0.3 N friction) = 5.8 N at 1 cm
handle_body:        # 3 cm knob, 50 g
  size: [0.03, 0.025, 0.025]
  offset: [0.0, 0.0, 0.0]
  mass: 0.05
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.010  # m of knob travel
  play: 0.002
  relatch_below: 0.01
grasp:
  grip: [0.0, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.18        # m of sliding
frame:              # cabinet front rail
  size: [0.03, 1.0, 0.7]
  offset: [0.04, -0.2, -0.05]
  color: [0.4, 0.4, 0.4, 1.0]
