# Fall-front cabinet flap (secretary desk) hinged along its BOTTOM edge: it is pulled toward the
# robot and falls open downward, and gravity pulls it further open the farther it is open (the
# opposite of flap.yaml, where gravity closes the top-hinged flap). A catch knob near the top edge
# must be slid UP past 1 cm to free it; a spring returns the knob. Mechanism frame: on the hinge
# axis at the flap's bottom edge.
description: Bottom-hinged fall-front flap with a catch knob slid up to unlatch; pulled open and down.
position: [0.84, 0.0, 0.08]
yaw_deg: 0.0
order: opening_first
opening:            # the bottom hinge: positive = top edge swings toward the robot and down
                    # ((-y) x (+z) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, -1.0, 0.0]
  lower: 0.0
  upper: 1.4
  damping: 0.5      # N m s/rad
  friction: 0.3     # N m (0.9 N at the grip, 0.32 m from the hinge)
panel:              # 0.5 m wide x 0.4 m high x 1.8 cm flap, 1.2 kg, standing above the hinge;
  size: [0.018, 0.5, 0.4]   # weight torque 2.35 N m x sin(opening): 2.9 N at the grip at the target
  offset: [0.009, 0.0, 0.2]
  mass: 1.2
  color: [0.72, 0.58, 0.42, 1.0]
handle:             # catch knob 4 cm in front of the flap, 32 cm above the hinge; positive = up
  type: prismatic
  origin: [-0.04, 0.0, 0.32]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 0.015
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 250.0   # N/m
  spring_rest: -0.01        # preload 2.5 N; 5 N (+0.5 N weight, +0.3 N friction) at 1 cm
handle_body:        # 3 cm knob, 50 g
  size: [0.03, 0.03, 0.03]
  offset: [0.0, 0.0, 0.0]
  mass: 0.05
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.010  # m of knob travel
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.4         # rad of flap opening
frame:              # desk carcass front
  size: [0.03, 0.6, 0.45]
  offset: [0.035, 0.0, 0.2]
  color: [0.4, 0.4, 0.4, 1.0]
