"""HR18, the 55 cm humanoid of seed 002 (Hemker, Sakamoto, Stelzer, von Stryk: walking speed
optimization with a surrogate model), as a ROS-free package.

- ``hr18.params``: the five optimization variables p (tables 1-2), the step timing, the ramp.
- ``hr18.kinematics``: the 6-DoF leg's forward and analytic inverse kinematics.
- ``hr18.walking``: the board's trajectory generator (eqs. 1-3) and the speed ramp.
- ``hr18.model``: the MuJoCo model (``build_spec``) and its physical parameters.
- ``hr18.sim``: ``Hr18Sim``, the simulated robot, one 10 ms tick per step.
- ``hr18.controller``: ``Hr18Board``, the SH7145 board's program with gyro stabilization.
- ``hr18.experiment``: the seed's ramp experiment and its score (``run_ramp``).
"""
