# Chapter 2 (2.2.2-2.3, Appendix 1): two ManGo robots carry the 0.6 kg box corner to corner
# of the 0.5 x 0.5 m square in 5 s with a set orientation, the box lying on the table.
chapter: mango
description: "2.3: two ManGo robots carry the 0.6 kg box corner to corner (Appendix 1), pneumatic drive"
plant:
  time_step: 0.004        # [s] plant step: peak grasp forces within 0.016 N (start peaks 0.002 N), the box's
                          # error within 0.02 mm of a 0.25 ms step's; the seal friction, explicit in the step,
                          # damps at h·c/m = 0.70 on the closed chain (1.17 for a free arm); a 2 s move wants
                          # 0.002 (benchmarks/bench_mango_time_step.py)
log_period: 0.008         # [s] every other step (a whole multiple of time_step)
settle_time: 0.5
path:
  start: [-0.545, 0.175]   # Appendix 1: p_x(0), p_y(0) [m]
  travel: [0.37, 0.37]     # [m], 0.0444*25 - 0.00592*125
  duration: 5.0            # [s]
  yaw: -45.0               # [deg], G's x axis normal to the path (ours)
  lift: 0.0                # on the table, as in the text
robots: []                 # Appendix 1's layout (workbench.planning.cooperative.appendix1_bases)
drive:
  kind: pneumatic
  substeps: 4              # four 1 ms flow steps of the chambers per plant step
  control_period: 0.001    # [s] the stroke controller at 1 kHz whatever the plant's step
  stroke_gains:
    k_i: 100.0   # integral action on the stroke error (workbench/systems/stroke_controller.py)
