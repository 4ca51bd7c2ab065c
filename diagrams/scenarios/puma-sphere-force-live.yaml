# puma-sphere-force (experiment 1.2.9 under law (14)) at the coarsest meshes and the largest
# step whose force over the force-controlled traverse stays within 2 % of the finest setting's
# (tissue and tool hints 0.0025 m at a 1 ms step), for watching it live: tissue and tool hints
# 0.01 m (≈ 100 contact polygons against ≈ 340) and a 2 ms step, about 5× less wall time than
# puma-sphere-force. benchmarks/bench_hydro_force.py measures it: the force within 0.43 %
# of the finest setting's, joint angles within 2e-5 rad. Each mesh is calibrated on itself at
# the operating depth, where force control holds the tool, so coarse meshes cost little here;
# under position control, where the depth leaves the calibration depth, they do (2.7 % at
# h = 5 mm with a 0.01 m tissue mesh): use puma-sphere-force for that.
chapter: puma
description: "puma-sphere-force at converged coarse meshes and a 2 ms step, for watching live"
plant:
  time_step: 0.002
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
  tissue_resolution_hint: 0.01
  tool_resolution_hint: 0.01
force_control:
  enabled: true
  desired_force: 20.0
  k_pf: 2500.0
  switch: schedule
  switch_time: 0.0
