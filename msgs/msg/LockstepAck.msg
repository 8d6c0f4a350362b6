# Lockstep barrier (lab_core.lockstep, steps 2-3). Nodes that must finish their work on
# a frame tick before the robot moves on (the tracker on its frame ticks, the optimizer
# on every observation) publish this on /lockstep/ack. The CPG lists them in its
# `lockstep_participants` parameter and computes the ticks after a frame tick only
# when every participant acknowledged it. A batch of ticks in which the MCU starts running
# another gait (a switch, a restart) goes out only once every participant that reads
# /cpg/gait (the optimizer) names that report in gait_report (lab_core.lockstep.report_key:
# a hash of its tick, gait and restart flag, so a restarted CPG's report is never mistaken
# for its predecessor's): what the robot runs is known to the optimizer before any frame
# after the change is measured.

uint64 tick                      # the control tick that was fully processed
string participant               # node name, e.g. "tracker_node", "optimizer_node"
uint64 next_tick                 # tracker: its next frame tick, where the bridge waits again; others: 0
uint64[] ahead_ticks             # tracker: the frame ticks after next_tick, ascending (up to 15): how far the
                                 # CPG may release ticks (its lockstep_frames_ahead) before this tracker frames
                                 # them; others: empty
uint64 horizon_tick 0            # optimizer: it acts on no frame before this tick, whatever it observes (the
                                 # simulation protocol mid-evaluation), so the CPG need not wait for its
                                 # acknowledgement of those; 0: it may act on the next frame
int64 gait_report -1             # optimizer: report_key of the latest /cpg/gait report it handled; -1: none
