# Chapter 2's claim that (28)-(30) extend to any number of robots: three ManGo robots carry
# the box along Appendix 1's path; the third grips its front face (+y_G, along the path).
chapter: mango
description: "2.2.2: three ManGo robots carry the box along Appendix 1's path, pneumatic drive"
plant:
  time_step: 0.004        # [s] plant step: peak grasp forces within 0.021 N (start peaks 0.010 N), the box's
                          # error within 0.02 mm of a 0.25 ms step's (benchmarks/bench_mango_time_step.py)
log_period: 0.008         # [s] every other step (a whole multiple of time_step)
settle_time: 0.5
path:
  start: [-0.545, 0.175]
  travel: [0.37, 0.37]
  duration: 5.0
  yaw: -45.0
  lift: 0.0
robots:
  - base: {translation: [0.0, 0.0, 0.0]}   # robot 1 at {S} (Appendix 1)
    grasp: [0.05, 0.0, 0.0]
  - base: {translation: [-0.72, 0.72, 0.0], rotation: !Rpy {deg: [0.0, 0.0, 180.0]}}  # robot 1 turned by pi about the path's midpoint
    grasp: [-0.05, 0.0, 0.0]
  - base: {translation: [-0.4, -0.05, 0.0], rotation: !Rpy {deg: [0.0, 0.0, -60.0]}}  # ours: a third base that reaches the front face all along
    grasp: [0.0, 0.05, 0.0]
drive:
  kind: pneumatic
  substeps: 4              # four 1 ms flow steps of the chambers per plant step
  control_period: 0.001    # [s] the stroke controller at 1 kHz whatever the plant's step
  stroke_gains:
    k_i: 100.0   # integral action on the stroke error (workbench/systems/stroke_controller.py)
