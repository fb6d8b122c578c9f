# Crane state from the crane PLC.

std_msgs/Header header     # stamp = time of the sample
string crane               # crane name, e.g. "ps" or "sb"
float64 boom_angle         # [rad] boom angle above the horizontal
float64 slew_angle         # [rad] slew angle of the crane house, counter-clockwise from the vessel x axis
float64 hoist_length       # [m] distance from the boom tip (main fall axle) to the main block
float64[] winch_payout     # [m] payout of each hoist winch since the reference, + paying out
                           #     (order: LF, RF, LR, RR for a 4-winch crane)
float64[] winch_speed      # [m/s] speed of each hoist winch, + paying out (same order)
