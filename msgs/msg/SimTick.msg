# Lockstep (lab_core.lockstep, step 1): the bridge has the state of control tick `tick`
# and no setpoints for it, so it waits; or it passes the end of a setpoint batch it has
# the next batch for (the CPG released frames ahead: lockstep_frames_ahead). Published once
# at every such tick (again only where it waits and nobody answers): with lockstep
# participants, exactly the tracker's frame ticks. Carries the state the lab
# needs at a frame, so the tracker needs no per-tick state topic: the LED, and every
# generalized coordinate of the model published on /robot_description (for renderers).

uint64 tick                      # control tick index k (10 ms period), 0 at start
builtin_interfaces/Time stamp    # sim time of tick k = k * 10 ms
geometry_msgs/Point led          # head LED in the arena (surface) frame [m]
float64[] qpos                   # MuJoCo qpos of the bridge's model, in the model's order [m, rad]
