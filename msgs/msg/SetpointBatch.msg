# Lockstep: the head MCU's setpoints for control ticks first_tick .. first_tick + n - 1,
# with n = len(positions) / len(name). The CPG sends one per release of its lockstep
# gate (lab_core.lockstep.CpgGate): the ticks from a frame tick up to the next one, for
# which no gait can arrive. The bridge steps through them without a round trip per tick.

uint64 first_tick                # control tick of the first row (sim time first_tick * 10 ms)
string[] name                    # joint_1 .. joint_7, head to tail
float64[] positions              # servo setpoints [rad], row-major: tick by tick, joints in `name` order
