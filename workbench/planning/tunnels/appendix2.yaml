# The reference tunnel of Appendix 2 (dissertation, Mathematica code), units m.
# Walls and corner points exactly as printed in Appendix 2; wall A is the path's left wall, wall B its
# right wall. exit_heading (ours): the path leaves the last corner (-0.08, 0.08) straight up,
# out of the channel between x = -0.16 and x = -0.08.
wall_a: [[-0.16, 0.16], [-0.16, 0.0], [0.0, 0.0], [0.0, 0.22], [0.16, 0.22], [0.16, 0.0]]
wall_b: [[0.08, 0.14], [0.08, -0.08], [0.24, -0.08], [0.24, 0.3], [-0.08, 0.3], [-0.08, 0.08]]
corners: [[0.08, 0.0], [0.08, 0.14], [0.16, 0.0], [0.16, 0.22], [0.0, 0.22], [-0.08, 0.08]]
exit_heading: [0.0, 1.0]
link_length: 0.1
