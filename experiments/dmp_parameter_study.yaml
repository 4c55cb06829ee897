# DMP parameter study (SPEC 7): a step-like 2D demonstration (100 points at 0.01 s, x and y in [0, 1]) learned and
# rolled out to its own goal; path error (both directions and the Hausdorff distance) vs
#   n_bfs in {10, 30, 50, 100, 500, 2000, 10000} (tau 1, dt 0.001),
#   dt in {0.05, 0.01, 0.005, 0.001} (n_bfs 2000),
#   tau in {0.1, 1, 10, 12, 15} (n_bfs 2000, dt 0.001),
# the grid of wbqp.dmp.study.SETTINGS. No robot, no controller: `wbqp compare` runs the study per formulation.
name: dmp_parameter_study
description: >
  DMP parameter study (thesis): how the number of basis functions, the integration step and the speed factor
  change the path error of the thesis's classic DMP, and of the robust formulation beside it.
study:
  formulations: [classic, robust]
