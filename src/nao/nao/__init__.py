"""NAO, the humanoid of seed 001 (a thesis on humanoid walking algorithms, SimTwo and Webots),
as a ROS-free package.

- ``nao.motor``: the DC motor and gearbox of table 4.2 (torque from voltage and joint speed).
- ``nao.model``: the MuJoCo model of 12 cuboids (table 4.1, appendix A) and the joints of table 4.3.
- ``nao.gait``: the trajectory gait (ten points per joint per cycle) and the init state machine.
- ``nao.sim``: ``NaoSim``, the simulated robot, one 5 ms controller period per step.
- ``nao.experiment``: the walking experiment (``walk``) and the fitness of eq. 4.1.
"""
