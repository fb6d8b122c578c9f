# An alarm about one crane's hook load or its inputs, published by hoist_estimator.
# Levels match diagnostic_msgs/DiagnosticStatus.

uint8 OK=0
uint8 WARN=1
uint8 ERROR=2
uint8 STALE=3

std_msgs/Header header     # stamp = time of the input that raised or cleared the alarm
string crane               # crane name, e.g. "ps" or "sb"
uint8 level                # [-] OK, WARN, ERROR or STALE (constants above)
string code                # stable upper-case code: OVERLOAD, DAF_EXCEEDED, SLACK_WIRE, SENSOR_DISAGREE,
                           #     SENSOR_STALE, INPUT_INVALID, MODEL_DIVERGENCE, FRICTION_ABNORMAL
string message             # human-readable explanation
float64 value              # value that was checked, in the unit of the code (N, -, s)
float64 limit              # limit it was checked against, same unit
