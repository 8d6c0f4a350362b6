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
# The findings of sec. VIII (amphibot.studies.findings holds each to these sentences): the sentence
# quoted, OCR cleaned; `also` quotes further sentences the criterion reads; `ocr` says what was
# reasoned out of a garbled reading.
findings:
  media_differ:
    section: VIII
    sentence: "This work has shown that the fastest gaits are considerably different from one medium to the other."
    also:
      - {section: abstract, sentence: "The main outcomes of the experiments are (1) optimal gaits are significantly different from one medium to the other, ..."}
    ocr: "the abstract's 'significantly differat from' reads 'different from'"
  slopes:
    section: VIII
    sentence: "For instance, crawling up a slope requires undulations with large amplitudes, while crawling down a slope requires very small amplitudes."
    also:
      - {section: VII-D, sentence: "The algorithm clearly found waves with higher amplitudes than for crawling on a plane, as it is the case for real snakes [44]."}
    ocr: "'unduIaupns with large ampllt.udes,e/vhll' reads 'undulations with large amplitudes, while'"
  phase_lag:
    section: VIII
    sentence: "And slow swimming requires shorter phase lags than slow crawling."
    ocr: "'slow crgwlin' reads 'slow crawling'"
  frequency_speed:
    section: VIII
    sentence: "In agreement with our previous studies [42], [3], frequency is the parameter whose influence on the speed of locomotion is the simplest: with all other parameters fixed (i.e., amplitude, phase lag, and amplitude gain), increasing the frequency generally leads to an increase of speed (in the range tested)."
    ocr: "'with' and 'other parameters fixed' are split by a line of the other column ('... paranadl-'): the lost word is 'all' (its tail 'adl-'); 'whos' reads 'whose'"
  frequency_optimum:
    section: VIII
    sentence: "But one should notice that the optimal gaits change with the frequency. It is therefore important to adapt all parameters when the frequency is changed."
    also:
      - {section: VII-C, sentence: "The amplitude and wavelength of the optimum are similar for the two frequencies, and only the alpha_1 parameter decreases with the frequency."}
      - {section: VII-D, sentence: "The parameters of the found optima are similar for both frequencies (with a slightly higher amplitude at 0.4 Hz)."}
      - {section: VII-D, sentence: "The optimal gaits are very similar for both frequencies, ..."}
    ocr: "'It is tferee important' reads 'It is therefore important'; 'only tlke parameter' is 'only the alpha_1 parameter' (alpha_1 is the one that changes: 0.82 -> 0.45)"
  peaked:
    section: VIII
    sentence: "Another important observation is that the optima are peaked. For a given medium and a given frequency, the speed of locomotion drops rapidly when the parameters are changed compared to their optimal values. In other words, two seemingly very similar gaits might result in dramatically different speeds of locomotion."
    also:
      - {section: abstract, sentence: "(2) the optimums are usually peaked, i.e. speed rapidly becomes suboptimal when the parameters are moved away from the optimal values"}
    ocr: "'dramatigal ... ifferent' (a column break) reads 'dramatically different'"
  evaluations:
    section: VIII
    sentence: "For instance, a systematic exploration of the three-dimensional parameter space considered during our experiments, with six steps for each parameter, would require 216 evaluations of the function, whereas the Powell's method can obtain similar results with an order of magnitude less evaluations (between 9 and 37 during the described experiments)."
    also:
      - {section: VIII, sentence: "The optimization takes in average 20 evaluations (i.e., less than [...] minutes), which seems acceptable for finding a good gait."}
    ocr: "'with[...] steps for each parameter' lost its number at a column break: six (216 = 6^3); 'leas th minutes' lost its number: left out"
  grid_similar:
    section: VIII
    sentence: "... whereas the Powell's method can obtain similar results with an order of magnitude less evaluations (between 9 and 37 during the described experiments)."
    also:
      - {section: VII-A, sentence: "The reason for the slightly lower quality of the optima found by Powell's algorithm (and for the fact that different optima were found) is likely due to variations in the estimation of the speed and our relatively large tolerance parameters of Powell's algorithm, which stops it a bit prematurely in this case. In practice this is not a problem since the obtained speeds are reasonable."}
      - {section: VII-B, sentence: "The average speed obtained with optimization is therefore very similar to the one found during systematic tests, which was 0.222 m/s (0.288 BL/s)."}
    ocr: "VII-A: 'speed &nd' reads 'speed and', 'Powell's atm' 'Powell's algorithm'"
# Sec. VII-D on the downhill speeds (amphibot.studies.findings.sim_down_bounds compares them with the protocol).
sim_down:
  section: VII-D
  sentence: "The obtained speeds are clearly physically unrealistic and are caused by the simplicity of the physical model that does not include velocity-dependent friction terms. The optimal gaits are very similar for both frequencies, and can be summarized as having the robot as straight as possible and letting it slide down the slope. This strategy is very different from the one found for climbing."
  ocr: "'da¢s n ... nclude' reads 'does not include'; 'having trr]'e r?bOt a_?hgtraight as p_ossible(??fd Iettir;gely'ri ... fowndtfe S|9Pg_' reads 'having the robot as straight as possible and letting it slide down the slope' (the verb is the likeliest reading); 'cimbing' 'climbing'"
