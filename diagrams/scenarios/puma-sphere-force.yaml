# Experiment 1.2.9: straight segments through 7 knots spread evenly over an arc of angle π on
# the sphere (central angle π/6 between knots), knots immersed h = 5 mm, tool along the normal,
# f_d = 20 N under position–force control (law (14) on the tool's prismatic joint from the
# start: the tool rests on its far stop until it meets the tissue; the arm's programme leaves
# it tool.standoff = 10 mm of travel to retract). `--set force_control.enabled=false` gives
# the same tip path under position control alone (tool on its retracted stop).
chapter: puma
description: "1.2.9: 7 knots over a π arc, h = 5 mm, position-force control with f_d = 20 N"
plant:
  time_step: 0.001
path:
  surface: sphere
  knots: 7
  depth: 0.005
  interpolation: segments
  arc_angle: 3.141592653589793
  arc_azimuth: 1.5707963267948966
  arc_tilt: 0.7853981633974483   # as in puma-sphere-position: the wrist stays far from θ5 = 0
  approach_time: 0.5
  dwell_time: 0.5
  traverse_time: 6.0
  hold_time: 0.5
contact:
  model: hydroelastic
  operating_depth: 0.002            # f_d = c·Δz at 2 mm: calibrate where force control works
force_control:
  enabled: true
  desired_force: 20.0
  k_pf: 2500.0
  switch: schedule
  switch_time: 0.0
