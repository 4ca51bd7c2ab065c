# Position–force control along the section of the sinusoidal zSurface of
# puma-zsurface-position: the arm follows the programme (knots 2 mm deep, spline, tool along
# the local normal), the tool joint holds f_d = 20 N under law (14) through the relief.
chapter: puma
description: "PUMA tool along the zSurface section under position-force control, f_d = 20 N"
plant:
  time_step: 0.001
path:
  surface: zsurface
  knots: 13
  depth: 0.002
  interpolation: spline
  section_start: [0.0, 0.35]
  section_end: [0.0, 0.65]
  approach_time: 0.5
  dwell_time: 0.5
  traverse_time: 3.0
  hold_time: 0.5
contact:
  model: hydroelastic
  operating_depth: 0.002
force_control:
  enabled: true
  desired_force: 20.0
  k_pf: 2500.0
  switch: schedule
  switch_time: 0.0
