# Light horizontal cabinet flap (0.6 kg) hinged along its top edge, pulled out and up; gravity
# closes it, but only weakly, and the hinge is nearly frictionless, so it swings easily and is
# opened farther than flap.yaml (0.5 rad). A bolt knob near the bottom edge slides SIDEWAYS toward
# the robot's RIGHT (-y, the other way than flap.yaml) past 1 cm to free the latch; a spring
# returns it. Mechanism frame: on the hinge axis at the flap's top edge.
description: Light top-hinged flap with a bolt slid sideways (right) to unlatch; opens out and up.
position: [0.79, 0.0, 0.75]
yaw_deg: 0.0
order: opening_first
opening:            # the top hinge: positive = bottom edge swings toward the robot and up
                    # (y x (-z) = -x)
  type: revolute
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 1.4
  damping: 0.1      # N m s/rad
  friction: 0.05    # N m (0.17 N at the grip, 0.30 m from the hinge)
panel:              # 0.5 m wide x 0.35 m high x 1.2 cm flap, 0.6 kg, hanging below the hinge;
  size: [0.012, 0.5, 0.35]  # weight torque 1.03 N m x sin(opening): 1.6 N at the grip at the target
  offset: [0.006, 0.0, -0.175]
  mass: 0.6
  color: [0.85, 0.8, 0.7, 1.0]
handle:             # bolt knob 4 cm in front of the flap, 30 cm below the hinge; positive = -y
  type: prismatic
  origin: [-0.04, 0.0, -0.30]
  axis: [0.0, -1.0, 0.0]
  lower: 0.0
  upper: 0.015
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 250.0   # N/m
  spring_rest: -0.012       # preload 3 N; 5.5 N (+0.3 N friction) at 1 cm
handle_body:        # 3 cm knob, 40 g
  size: [0.03, 0.03, 0.03]
  offset: [0.0, 0.0, 0.0]
  mass: 0.04
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.010  # m of bolt travel
  play: 0.003
  relatch_below: 0.02
grasp:
  grip: [0.0, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0]
  tool_x: [0.0, 0.0, -1.0]
target: 0.5         # rad of flap opening
frame:              # wall-cabinet front
  size: [0.03, 0.6, 0.45]
  offset: [0.035, 0.0, -0.18]
  color: [0.4, 0.4, 0.4, 1.0]
