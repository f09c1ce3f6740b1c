# Cabinet sliding door as sliding_door.yaml (slides toward the cabinet's left, latch knob pushed UP
# past 1 cm), in a cabinet turned -20 degrees about the vertical (yaw_deg): the door runs
# obliquely, along (+0.34, +0.94, 0) in the base frame, i.e. to the robot's left and away from it,
# and the tool (approach in the mechanism frame) points 20 degrees off straight ahead. Mechanism
# frame: on the door's front face, at the knob's height and closed position; the grip goes from
# (0.75, -0.10) to (0.81, 0.07) m in the base frame.
description: Sliding door turned -20 deg (runs obliquely, left and away); knob pushed up to unlatch.
position: [0.778, -0.110, 0.40]
yaw_deg: -20.0
order: opening_first
opening:            # the runners: positive = door slides toward +y of the mechanism frame
  type: prismatic
  origin: [0.0, 0.0, 0.0]
  axis: [0.0, 1.0, 0.0]
  lower: 0.0
  upper: 0.35
  damping: 5.0      # N s/m
  friction: 2.0     # N
panel:              # 0.5 m x 0.6 m x 1.8 cm panel, 3 kg; the knob sits 5 cm from its -y edge
  size: [0.018, 0.5, 0.6]
  offset: [0.009, 0.2, -0.05]
  mass: 3.0
  color: [0.72, 0.58, 0.42, 1.0]
handle:             # latch knob on a vertical slide, 3 cm in front of the panel; positive = up
  type: prismatic
  origin: [-0.03, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  lower: 0.0
  upper: 0.015
  damping: 1.0      # N s/m
  friction: 0.3     # N
  spring_stiffness: 300.0   # N/m
  spring_rest: -0.008       # preload 2.4 N against the rest stop; 5.4 N (+0.5 N weight) at 1 cm
handle_body:        # 3 cm knob, 50 g
  size: [0.03, 0.025, 0.025]
  offset: [0.0, 0.0, 0.0]
  mass: 0.05
  color: [0.8, 0.8, 0.85, 1.0]
latch:
  threshold: 0.010  # m of knob lift
  play: 0.002
  relatch_below: 0.01
grasp:
  grip: [0.0, 0.0, 0.0]
  approach: [1.0, 0.0, 0.0] # in the mechanism frame: the tool is turned by yaw_deg too
  tool_x: [0.0, 0.0, -1.0]
target: 0.18        # m of sliding
frame:              # cabinet front rail
  size: [0.03, 1.0, 0.7]
  offset: [0.04, 0.2, -0.05]
  color: [0.4, 0.4, 0.4, 1.0]
