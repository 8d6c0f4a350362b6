# Lockstep barrier (lab_core.lockstep, steps 2-3). Nodes that must finish their work on
# a frame tick before the robot moves on (the tracker on its frame ticks, the optimizer
# on every observation) publish this on /lockstep/ack. The CPG lists them in its
# `lockstep_participants` parameter and computes the ticks after a frame tick only
# when every participant acknowledged it.

uint64 tick                      # the control tick that was fully processed
string participant               # node name, e.g. "tracker_node", "optimizer_node"
uint64 next_tick                 # tracker: its next frame tick, where the bridge waits again; others: 0
