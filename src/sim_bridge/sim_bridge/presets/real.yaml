format: amphibot-preset/1
name: real
robot: amphibot
description: fitted to seed 000's real-robot figures (amphibot calibrate)
parameters:
  mu_parallel: 0.13939259157172687
  mu_perpendicular: 1.4931546095796155
  kp_nm_per_rad:
  - 3.371243906581576
  - 4.494991875442101
  - 5.618739844302626
  - 6.742487813163152
  - 5.618739844302626
  - 4.494991875442101
  - 3.371243906581576
  kd_nm_s_per_rad:
  - 0.05618739844302626
  - 0.07491653125736836
  - 0.09364566407171045
  - 0.11237479688605252
  - 0.09364566407171045
  - 0.07491653125736836
  - 0.05618739844302626
  torque_limit_nm: 0.14806817264758795
  back_emf_damping_nm_s_per_rad: 0.005672647514421442
  wheel_viscous_perpendicular_n_s_per_m: 0.00472943097236563
  fluid_coefficients:
  - 0.6440706877309464
  - 0.3220353438654732
  - 1.9322120631928392
  - 1.781898058607722
  - 1.0
  tether_drag_n_s_per_m: 0.135730526247896
provenance:
  targets:
    crawl_0.4/grid_max_mps: 0.201
    crawl_0.4/optimum_1_mps: 0.178
    crawl_0.4/optimum_2_mps: 0.169
    crawl_0.4/best_cell_distance_cells: 1.0
    crawl_1.0/grid_max_mps: 0.278
    crawl_1.0/optimum_1_mps: 0.296
    crawl_1.0/best_cell_distance_cells: 1.0
    swim_0.4/grid_max_mps: 0.147
    swim_0.4/optimum_1_mps: 0.136
    swim_0.4/best_cell_distance_cells: 1.0
    swim_1.0/grid_max_mps: 0.222
    swim_1.0/optimum_1_mps: 0.249
    swim_1.0/best_cell_distance_cells: 1.0
  residuals:
    crawl_0.4/grid_max_mps: -0.2186
    crawl_0.4/optimum_1_mps: -0.1781
    crawl_0.4/optimum_2_mps: -0.2785
    crawl_0.4/best_cell_distance_cells: 0.23
    crawl_1.0/grid_max_mps: 0.0932
    crawl_1.0/optimum_1_mps: -0.1224
    crawl_1.0/best_cell_distance_cells: 0.0
    swim_0.4/grid_max_mps: -0.0893
    swim_0.4/optimum_1_mps: -0.0462
    swim_0.4/best_cell_distance_cells: 0.0
    swim_1.0/grid_max_mps: 0.0372
    swim_1.0/optimum_1_mps: -0.0788
    swim_1.0/best_cell_distance_cells: 0.0
  fitted:
    mu_parallel: 0.13939259157172687
    mu_perpendicular: 1.4931546095796155
    wheel_viscous_perpendicular_n_s_per_m: 0.00472943097236563
    torque_limit_nm: 0.14806817264758795
    back_emf_damping_nm_s_per_rad: 0.005672647514421442
    gain_scale: 0.5618739844302626
    fluid_drag_scale: 1.288141375461893
    fluid_lift_scale: 1.781898058607722
    tether_drag_n_s_per_m: 0.135730526247896
  optimizer: cmaes (popsize 8, seed 0), 40 candidates per stage
  evaluations: 5960
  stages:
  - crawl
  - swim
  date: '2026-12-21'
  code_version: 87e35dd
  command: amphibot calibrate --budget 40 --popsize 8 --seed 0 --stages crawl,swim
    --start sim
