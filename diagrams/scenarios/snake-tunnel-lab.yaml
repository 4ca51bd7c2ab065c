# 3.3, scaled: the lab SnakeMan, 7 links of 0.1 m and 0.15 kg, through the Appendix 2 tunnel.
# Claim C9: drives of at most 45 kgf·cm (4.41 N·m). Radius r_4 = 0.057 m of appendix2_radii
# (the largest planned clearance of the nine). The tip speed is ours (the text gives none):
# 1.44 m of travel in 10 s, peak 0.27 m/s.
chapter: snake
description: "3.3: 7 × 0.1 m × 0.15 kg SnakeMan through the Appendix 2 tunnel (computed torque)"
plant:
  time_step: 0.001
log_period: 0.01
gravity_direction: in_plane
tunnel:
  name: appendix2
  wall_thickness: 0.002
  wall_height: 0.05
arm:
  links: 7
  link_length: 0.1
  link_mass: 0.15
  link_radius: 0.008
  carriage_mass: 0.5
path:
  radius: 0.057
  lead_out: 0.05
motion:
  traverse_time: 10.0
  hold_time: 0.5
  reference_period: 0.002
drive:
  kind: computed_torque
  natural_frequency: 20.0
  damping_ratio: 1.0
