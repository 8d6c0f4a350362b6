# What seed 000 (Crespi & Ijspeert 2008, "Online optimization of swimming and crawling
# in an amphibious snake robot") reports for each of its ten experimental conditions,
# read from the OCR text `../shared/seeds/000_7e72b36d9d555e6a.txt` (sec. VII, VIII).
#
# The OCR interleaves the two columns of the paper; every number below was located in
# its sentence, and every speed pair was checked with BL/s = m/s / 0.77 (the robot's
# length; a test repeats the check). `uncertain` lists the fields whose reading is not
# certain, with why. Units: degrees for A (as the paper), cycles for Phi, m/s and BL/s.
#
# Per condition:
#   optimum:      the Powell optimum the text gives (for several optima: the first one,
#                 or the best one where the text names a best); speeds are the text's
#                 (an average over the runs where it says so, see `optimum_is`)
#   other_optima: further optima the text names
#   grid_max:     the highest speed of the systematic tests (alpha_1 = 1, 36 cells)
#   evaluations:  Powell evaluations per run (an average over the five runs on the real
#                 robot; the number of the one simulated run)
#   iterations:   Powell iterations per run
body_length_m: 0.77
grid_3d_evaluations: 216      # sec. VIII: a 6 x 6 x 6 grid over (A, Phi, alpha_1)
powell_evaluations_range: [9, 37]   # sec. VIII: "between 9 and 37 during the described experiments"
conditions:
  crawl_0.4:
    section: VII-A
    figure: 8
    optimum_is: "average of the runs that converged to the first of two optima"
    optimum: {amplitude_deg: 52.3, phase_lag: 0.87, amplitude_gain: 0.70, speed_mps: 0.178, speed_blps: 0.231}
    other_optima:
      - {amplitude_deg: 52.3, phase_lag: 1.05, amplitude_gain: 0.50, speed_mps: 0.169, speed_blps: 0.220}
    grid_max: {speed_mps: 0.201, speed_blps: 0.261}
    evaluations: 32.2
    iterations: 2
    uncertain: []
  crawl_1.0:
    section: VII-A
    figure: 8
    optimum_is: "average of the five runs (a single optimum)"
    optimum: {amplitude_deg: 52.8, phase_lag: 1.24, amplitude_gain: 0.81, speed_mps: 0.296, speed_blps: 0.384}
    other_optima: []
    grid_max: {speed_mps: 0.278, speed_blps: 0.361}
    evaluations: 29.2
    iterations: 2
    uncertain:
      - "optimum.amplitude_gain: the text says 0.81, the caption of fig. 7 (the same gait) says 0.90"
  swim_0.4:
    section: VII-B
    figure: 10
    optimum_is: "best of several optima (their average speed is 0.132 m/s, 0.171 BL/s)"
    optimum: {amplitude_deg: 42.0, phase_lag: 0.45, amplitude_gain: 0.50, speed_mps: 0.136, speed_blps: 0.177}
    other_optima: []
    average_speed: {speed_mps: 0.132, speed_blps: 0.171}
    grid_max: {speed_mps: 0.147, speed_blps: 0.191}
    evaluations: 14.4
    iterations: 1
    uncertain: []
  swim_1.0:
    section: VII-B
    figure: 10
    optimum_is: "best of four optima, all at A = 52.9 deg (their average speed is 0.220 m/s, 0.286 BL/s)"
    optimum: {amplitude_deg: 52.9, phase_lag: 1.05, amplitude_gain: 0.82, speed_mps: 0.249, speed_blps: 0.323}
    other_optima: []
    average_speed: {speed_mps: 0.220, speed_blps: 0.286}
    grid_max: {speed_mps: 0.222, speed_blps: 0.288}
    evaluations: 10.4
    iterations: 1
    uncertain: []
  sim_flat_0.4:
    section: VII-C
    figure: 11
    optimum_is: "the simulated run's optimum"
    optimum: {amplitude_deg: 37.4, phase_lag: 0.45, amplitude_gain: 0.82, speed_mps: 0.207, speed_blps: 0.269}
    other_optima: []
    grid_max: {speed_mps: 0.222, speed_blps: 0.288}
    evaluations: 9
    iterations: 1
    uncertain: []
  sim_flat_1.0:
    section: VII-C
    figure: 11
    optimum_is: "the simulated run's optimum"
    optimum: {amplitude_deg: 41.5, phase_lag: 0.56, amplitude_gain: 0.45, speed_mps: 0.401, speed_blps: 0.521}
    other_optima: []
    grid_max: {speed_mps: 0.415, speed_blps: 0.539}
    evaluations: 14
    iterations: 1
    uncertain: []
  sim_up_0.4:
    section: VII-D
    figure: 13
    optimum_is: "the simulated run's optimum"
    optimum: {amplitude_deg: 57.4, phase_lag: 0.69, amplitude_gain: 0.70, speed_mps: 0.054, speed_blps: 0.070}
    other_optima: []
    grid_max: {speed_mps: 0.055, speed_blps: 0.071}
    evaluations: 17
    iterations: 2
    uncertain:
      - "evaluations: the OCR reads 'a total of 1' (digits lost at a column break); 17 is the number the next paragraph gives for -15 deg at 0.4 Hz"
  sim_up_1.0:
    section: VII-D
    figure: 13
    optimum_is: "the simulated run's optimum (fig. 12 shows it: A = 51 deg, Phi = 0.68, alpha_1 = 0.78)"
    optimum: {amplitude_deg: 51.5, phase_lag: 0.68, amplitude_gain: 0.78, speed_mps: 0.117, speed_blps: 0.152}
    other_optima: []
    grid_max: {speed_mps: 0.109, speed_blps: 0.142}
    evaluations: 22
    iterations: 2
    uncertain: []
  sim_down_0.4:
    section: VII-D
    figure: 14
    optimum_is: "the simulated run's optimum (a straight body sliding down; the paper calls the speeds physically unrealistic)"
    optimum: {amplitude_deg: 0.2, phase_lag: 1.31, amplitude_gain: 0.18, speed_mps: 118.7, speed_blps: 154.2}
    other_optima: []
    grid_max: {speed_mps: 95.3, speed_blps: 123.8}
    evaluations: 17
    iterations: 2
    uncertain: []
  sim_down_1.0:
    section: VII-D
    figure: 14
    optimum_is: "the simulated run's optimum"
    optimum: {amplitude_deg: 0.3, phase_lag: 1.41, amplitude_gain: 0.11, speed_mps: 118.7, speed_blps: 154.2}
    other_optima: []
    grid_max: {speed_mps: 100.6, speed_blps: 130.6}
    evaluations: 22
    iterations: 2
    uncertain:
      - "optimum.amplitude_deg: the OCR reads '/bf: 0.3'; 0.3 is the only number in it"
      - "optimum.speed_mps: 118.7 m/s is the very number given at 0.4 Hz; it may be a copy in the paper or the OCR"
