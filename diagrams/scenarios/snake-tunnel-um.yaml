# 3.3: the UM run, 17 links of 1 m and 1.5 kg through the Appendix 2 tunnel ×10.
# Claim C9: torques below 60 kgf·m (588 N·m). Radius r_4 = 0.57 m (appendix2_radii(1.0)).
# The tip speed is ours (the text gives none): 14.4 m of travel in 30 s, peak 0.9 m/s.
chapter: snake
description: "3.3: 17 × 1 m × 1.5 kg arm through the Appendix 2 tunnel ×10 (the UM run)"
plant:
  time_step: 0.001
log_period: 0.02
gravity_direction: in_plane
tunnel:
  name: appendix2_x10
  wall_thickness: 0.02
  wall_height: 0.5
arm:
  links: 17
  link_length: 1.0
  link_mass: 1.5
  link_radius: 0.08
  carriage_mass: 5.0
path:
  radius: 0.57
  lead_out: 0.5
motion:
  traverse_time: 30.0
  hold_time: 1.0
  reference_period: 0.005
drive:
  kind: computed_torque
  natural_frequency: 20.0
  damping_ratio: 1.0
