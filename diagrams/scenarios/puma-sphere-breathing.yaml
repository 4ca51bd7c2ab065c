# The patient breathes: the arc of puma-sphere-position (h = 2 mm, so c·h = f_d = 20 N) while
# the tissue moves ±3 mm along its normal at 0.25 Hz. Position–force control on; the study
# puma-breathing compares it with position control over amplitude × frequency.
chapter: puma
description: "Breathing tissue (3 mm, 0.25 Hz) under the arc of 1.2.5, position-force control"
plant:
  time_step: 0.001
path:
  surface: sphere
  knots: 9
  depth: 0.002
  interpolation: spline
  arc_angle: 1.5707963267948966
  arc_azimuth: 1.5707963267948966
  arc_tilt: 0.7853981633974483
  approach_time: 0.5
  dwell_time: 0.5
  traverse_time: 6.0
  hold_time: 0.5
contact:
  model: kelvin_voigt
breathing:
  amplitude: 0.003
  frequency: 0.25
force_control:
  enabled: true
  desired_force: 20.0
  k_pf: 2500.0
  switch: schedule
  switch_time: 0.0
