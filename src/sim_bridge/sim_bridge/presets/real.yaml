format: amphibot-preset/1
name: real
robot: amphibot
description: fitted to seed 000's real-robot figures (amphibot calibrate)
parameters:
  mu_parallel: 0.05688443226651861
  mu_perpendicular: 2.970112155316946
  kp_nm_per_rad:
  - 4.163171072407717
  - 5.55089476321029
  - 6.938618454012863
  - 8.326342144815435
  - 6.938618454012863
  - 5.55089476321029
  - 4.163171072407717
  kd_nm_s_per_rad:
  - 0.06938618454012863
  - 0.09251491272017152
  - 0.1156436409002144
  - 0.13877236908025725
  - 0.1156436409002144
  - 0.09251491272017152
  - 0.06938618454012863
  torque_limit_nm: 0.24558346523879698
  back_emf_damping_nm_s_per_rad: 0.03910228018789478
  wheel_viscous_parallel_n_s_per_m: 0.7548931130788024
  wheel_viscous_perpendicular_n_s_per_m: 0.018902008209646166
  fluid_coefficients:
  - 0.8245345649897525
  - 0.41226728249487626
  - 2.4736036949692575
  - 2.372304862523864
  - 1.0
  tether_drag_n_s_per_m: 0.15776529621751545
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
    crawl_0.4/grid_max_mps: -0.0905
    crawl_0.4/optimum_1_mps: -0.0694
    crawl_0.4/optimum_2_mps: -0.1256
    crawl_0.4/best_cell_distance_cells: 0.23
    crawl_1.0/grid_max_mps: -0.0294
    crawl_1.0/optimum_1_mps: -0.1408
    crawl_1.0/best_cell_distance_cells: 0.0
    swim_0.4/grid_max_mps: -0.0572
    swim_0.4/optimum_1_mps: -0.0155
    swim_0.4/best_cell_distance_cells: 0.0
    swim_1.0/grid_max_mps: 0.0891
    swim_1.0/optimum_1_mps: -0.099
    swim_1.0/best_cell_distance_cells: 0.2
  fitted:
    mu_parallel: 0.05688443226651861
    mu_perpendicular: 2.970112155316946
    wheel_viscous_parallel_n_s_per_m: 0.7548931130788024
    wheel_viscous_perpendicular_n_s_per_m: 0.018902008209646166
    torque_limit_nm: 0.24558346523879698
    back_emf_damping_nm_s_per_rad: 0.03910228018789478
    gain_scale: 0.6938618454012863
    fluid_drag_scale: 1.649069129979505
    fluid_lift_scale: 2.372304862523864
    tether_drag_n_s_per_m: 0.15776529621751545
  optimizer: cmaes (popsize 8, seed 0), 72 candidates per stage
  evaluations: 10728
  stages:
  - crawl
  - swim
  date: '2026-12-21'
  code_version: 97a10bc
  command: amphibot calibrate --budget 72 --popsize 8 --seed 0 --stages crawl,swim
    --start sim
