format: amphibot-preset/1
name: sim
robot: amphibot
description: the seed's simulator (Crespi & Ijspeert 2008, sec. V-VII) as sim_bridge.robot.RobotSpec's defaults
parameters: {}
provenance:
  source: "seed 000: length 0.77 m, density slightly below water, wheel law eq. 6 with mu_perp 1.0 and
    mu_par 0.05, 4.2 mNm x 125 servo limit, PD gains larger mid-body; the cross-section, rotor inertia and
    gains are assumptions documented in sim_bridge/robot.py"
  fitted: false
