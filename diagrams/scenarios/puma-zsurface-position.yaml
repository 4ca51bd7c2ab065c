# Position control along a section of the sinusoidal zSurface (surface B), h = 2 mm.
# The section x = 0, y from 0.35 to 0.65 m crosses two thirds of a period of the sin²(7(y − y0))
# relief (33 mm peak to trough).
chapter: puma
description: "PUMA tool along a section of the sinusoidal zSurface, h = 2 mm, position control"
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
  dwell_time: 0.25
  traverse_time: 3.0
  hold_time: 0.5
contact:
  model: hydroelastic
  operating_depth: 0.002
