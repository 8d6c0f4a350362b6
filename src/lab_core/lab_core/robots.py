"""The robots the lab holds, by name (DESIGN: one contract in the lab core, one folder per robot).

``amphibot`` (seed 000, the default): the amphibious snake AmphiBot II, its constants in
:mod:`lab_core.robot`, its body in ``sim_bridge``, its head MCU in ``cpg_node``. ``hr18``
(seed 002): the HR18 humanoid, all of it in the ROS-free package ``hr18`` (model, walking
generator and board, the speed-ramp experiment). ``nao`` (seed 001): the NAO humanoid of the
thesis, in the ROS-free package ``nao`` (its 12 cuboids, DC motors, the trajectory gait, the walk),
its body and board in ``sim_bridge`` and ``cpg_node`` with ``robot:=nao``, its GA study ``amphibot
reproduce --robot nao``. Commands take ``--robot NAME``; a command a robot does not have yet says so
in one line.
"""

from __future__ import annotations

ROBOT_NAMES: tuple[str, ...] = ("amphibot", "hr18", "nao")
"""Every robot the lab holds."""
DEFAULT_ROBOT: str = "amphibot"
"""The robot a command runs when none is named."""
ROBOT_SEEDS: dict[str, str] = {"amphibot": "seed 000 (Crespi & Ijspeert 2008)",
                               "hr18": "seed 002 (HR18, DACE kriging + SQP)",
                               "nao": "seed 001 (NAO, a GA-found trajectory gait)"}
"""The paper each robot comes from."""
