# Vessel motion from the motion reference unit (MRU), at the vessel's centre of gravity.
# Axes follow REP-103 (x forward, y port, z up); angles are right-handed about x (roll) and y (pitch).
# A field the MRU does not provide is NaN.

std_msgs/Header header     # stamp = time of the MRU sample; frame_id = MRU frame (e.g. "vessel_cog")
float64 heave              # [m] vertical displacement of the vessel CoG from its mean, up positive
float64 roll               # [rad] roll angle about the vessel x axis, starboard down positive (REP-103)
float64 pitch              # [rad] pitch angle about the vessel y axis, bow down positive (REP-103)
float64 heave_rate         # [m/s] time derivative of heave
float64 roll_rate          # [rad/s] time derivative of roll
float64 pitch_rate         # [rad/s] time derivative of pitch
float64 heave_accel        # [m/s^2] second time derivative of heave (NaN if not measured)
float64 roll_accel         # [rad/s^2] second time derivative of roll (NaN if not measured)
float64 pitch_accel        # [rad/s^2] second time derivative of pitch (NaN if not measured)
