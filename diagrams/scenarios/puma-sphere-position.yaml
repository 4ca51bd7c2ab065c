# Experiment 1.2.5: position control on the sphere (surface A), immersion h = 2 mm.
# Contact c = 10000 N/m, k = 100 N·s/m, f = 0.25 (eq. 9–10); drives and PD gains of 1.2.5
# (b1 = 4000, b2 = 1000, k1/k2 per joint) are DriveConfig's defaults.
chapter: puma
description: "1.2.5: PUMA tool along an arc over the sphere, h = 2 mm, position control"
plant:
  time_step: 0.001
path:
  surface: sphere
  knots: 9
  depth: 0.002
  interpolation: spline
  arc_angle: 1.5707963267948966   # π/2 central angle, centred on the sphere's top
  arc_azimuth: 1.5707963267948966 # the arc's horizontal diameter along y
  arc_tilt: 0.7853981633974483    # arc plane tilted 45° about it, apex away from the arm:
                                  # keeps the wrist 70° from its singularity (vertical: 13°)
  approach_time: 0.5
  dwell_time: 0.25
  traverse_time: 3.0
  hold_time: 0.5
contact:
  model: hydroelastic
  operating_depth: 0.002
