# Control parameters of the head CPG (seed eq. 3-5), as sent over the radio link.
# The CPG node validates every field and rejects the whole message (keeping the
# last good gait) when one is out of range; the ranges are in cpg_node.params.

std_msgs/Header header           # stamp: earliest sim time to apply it (the CPG applies it at the first
                                 # tick at or after the stamp; 0 = at the next tick)
float64 frequency_hz             # oscillation frequency nu [Hz]
float64 amplitude_left_rad       # A_L, left-side amplitude [rad]; straight gait: A_L = A_R = A/2
float64 amplitude_right_rad      # A_R, right-side amplitude [rad]; A_L != A_R gives a turning offset
float64 phase_lag_cycles         # Phi = N * dphi, total head-to-tail phase lag [cycles]; > 0: head-to-tail wave
float64 amplitude_gain           # alpha_1, amplitude gain of the head joint [1]; alpha rises linearly to 1.0 at the tail
bool restart                     # true: at the apply time the oscillators also restart from their power-on
                                 # state (a reset of the MCU), as the simulation protocol's reset needs
