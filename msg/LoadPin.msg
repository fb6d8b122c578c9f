# One load-measuring pin (the shaft of a measuring/equalizer sheave in the hoist reeving).

std_msgs/Header header     # stamp = time of the sample
string crane               # crane name, e.g. "ps" (port side) or "sb" (starboard)
uint8 sensor_id            # sensor number on that crane, 1 or 2
float64 pin_force          # [N] raw force on the pin, before any correction factor
                           #     (wire force = 0.5 * pin_force / cos(beta), thesis eq. 3.1)
