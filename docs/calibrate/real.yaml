format: amphibot-preset/1
name: real
robot: amphibot
description: fitted to seed 000's real-robot figures (amphibot calibrate)
parameters:
  mu_parallel: 0.08268153762827615
  mu_perpendicular: 1.47174974405373
  kp_nm_per_rad:
  - 3.9653860372612577
  - 5.28718138301501
  - 6.608976728768763
  - 7.930772074522515
  - 6.608976728768763
  - 5.28718138301501
  - 3.9653860372612577
  kd_nm_s_per_rad:
  - 0.06608976728768763
  - 0.08811968971691686
  - 0.11014961214614606
  - 0.13217953457537526
  - 0.11014961214614606
  - 0.08811968971691686
  - 0.06608976728768763
  torque_limit_nm: 0.13370906473467561
  back_emf_damping_nm_s_per_rad: 0.008959675942312305
  wheel_viscous_perpendicular_n_s_per_m: 0.7765771125562566
  fluid_coefficients:
  - 0.535080976898387
  - 0.2675404884491935
  - 1.605242930695161
  - 1.618599533603012
  - 1.0
  tether_drag_n_s_per_m: 0.1651835829959974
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
    crawl_0.4/grid_max_mps: -0.0068
    crawl_0.4/optimum_1_mps: -0.0251
    crawl_0.4/optimum_2_mps: -0.1082
    crawl_0.4/best_cell_distance_cells: 0.23
    crawl_1.0/grid_max_mps: 0.3136
    crawl_1.0/optimum_1_mps: 0.0862
    crawl_1.0/best_cell_distance_cells: 0.0
    swim_0.4/grid_max_mps: -0.0491
    swim_0.4/optimum_1_mps: 0.0065
    swim_0.4/best_cell_distance_cells: 0.0
    swim_1.0/grid_max_mps: 0.0169
    swim_1.0/optimum_1_mps: -0.0803
    swim_1.0/best_cell_distance_cells: 0.29
  fitted:
    mu_parallel: 0.08268153762827615
    mu_perpendicular: 1.47174974405373
    wheel_viscous_perpendicular_n_s_per_m: 0.7765771125562566
    torque_limit_nm: 0.13370906473467561
    back_emf_damping_nm_s_per_rad: 0.008959675942312305
    gain_scale: 0.6608976728768763
    fluid_drag_scale: 1.070161953796774
    fluid_lift_scale: 1.618599533603012
    tether_drag_n_s_per_m: 0.1651835829959974
  optimizer: cmaes (popsize 8, seed 0), 56 candidates per stage
  evaluations: 8344
  stages:
  - crawl
  - swim
  date: '2026-12-21'
  code_version: a865940
  command: amphibot calibrate --budget 56 --popsize 8 --seed 0 --stages crawl,swim
    --start sim
