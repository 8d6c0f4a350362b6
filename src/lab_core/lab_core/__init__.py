"""The lab core: what crosses AmphiBot II's devices (ROS-free; ``lab_core.ros`` is its one ROS-side module).

- ``lab_core.robot``: joints and their names, body length, the control tick, the model's names;
- ``lab_core.gait``: the gait parameters the radio carries to the head MCU;
- ``lab_core.worlds``: worlds and arenas (the sim's physics, the tracker's arena, the protocols' bounds);
- ``lab_core.lockstep``: the lockstep protocol's participants and the tick's step order;
- ``lab_core.ros``: message conversions and the nodes' main loop (the only module that imports ROS).
"""
