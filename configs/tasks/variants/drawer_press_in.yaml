# Cabinet drawer with a thumb latch: a push-button on top of the drawer's handle bar must be
# PRESSED IN (down, along the tool's approach axis) by 8 mm to free the drawer, which is then
# pulled out toward the robot; a spring returns the button. The tool grasps the handle bar from
# above (approach straight down), so the press-in motion is orthogonal to the pull. The button is
# mounted on the drawer and moves with it (opening_first). A low drawer, closer than drawer.yaml:
# the tool can point down only well inside the arm's reach (the grip goes from x = 0.74 to 0.59 m).
# Mechanism frame: at the drawer's front face, at the top of the handle bar.
description: Low drawer grasped from above, unlatched by pressing a thumb button in; pulled out.
position: [0.78, 0.0, 0.28]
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
  offset: [0.2, 0.0, -0.06]
  mass: 2.0
  color: [0.72, 0.58, 0.42, 1.0]
handle:             # button on the handle bar, 4 cm in front of the drawer; positive = pressed down
  type: prismatic
  origin: [-0.04, 0.0, 0.0]
  axis: [0.0, 0.0, -1.0]
  lower: 0.0
  upper: 0.012
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 300.0   # N/m
  spring_rest: -0.01        # preload 3 N; 5.4 N (-0.5 N weight, +0.3 N friction) at 8 mm = 5.2 N
handle_body:        # 3 cm button, 50 g
  size: [0.03, 0.03, 0.015]
  offset: [0.0, 0.0, -0.0075]
  mass: 0.05
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.008  # m of button travel
  play: 0.002
  relatch_below: 0.01
grasp:
  grip: [0.0, 0.0, 0.0]     # top of the button
  approach: [0.0, 0.0, -1.0]  # tool pointing down onto the button
  tool_x: [-1.0, 0.0, 0.0]
target: 0.15        # m of drawer travel
frame:              # cabinet carcass
  size: [0.45, 0.5, 0.25]
  offset: [0.24, 0.0, -0.06]
  color: [0.4, 0.4, 0.4, 1.0]
