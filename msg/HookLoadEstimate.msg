# Estimated true hook load of one crane, published by hoist_estimator.
# Forces are in newtons; the hook load is the force the load and rigging put on the main block
# hook (static weight plus dynamic part), not the friction-biased reading of the load pins.

uint8 WINCH_IDLE=0
uint8 WINCH_HOISTING=1
uint8 WINCH_LOWERING=2

uint8 STATUS_OK=0                   # estimating; the crane's friction is learned
uint8 STATUS_LEARNING=1             # estimating; the friction is still being learned (hook_load_sigma includes it)
uint8 STATUS_REINITIALIZING=2       # resumed from the state file after a restart; the model is re-settling
uint8 STATUS_MODEL_ONLY=3           # no plausible pin reading fused: static load held, dynamics from the model

std_msgs/Header header              # stamp = time of the newest input used; frame_id = crane frame
string crane                        # crane name, e.g. "ps" or "sb"
float64 hook_load                   # [N] estimated true hook load, static + dynamic
float64 hook_load_sigma             # [N] 1-sigma uncertainty of hook_load
float64 static_load                 # [N] estimated static part of the hook load (weight carried by this crane)
float64 dynamic_amplification       # [-] dynamic amplification factor: max over the DAF window of hook load / static load
                                    #     (NaN while the model settles, the first 10 s after a start)
float64 plc_load                    # [N] what the crane PLC would display: constant correction factor x
                                    #     sum of the pins' wire forces x falls factor (thesis eq. 3.2)
float64 corrected_load              # [N] pin readings corrected by the live sheave-friction model
float64[] pin_wire_force_corrected  # [N] friction-corrected wire force per load pin, in sensor_id order
float64 correction_factor           # [-] live correction factor C_f = true load / pin-based load (eq. 3.3)
uint8 winch_mode                    # [-] winch mode: 0 idle, 1 hoisting, 2 lowering (constants above)
bool sheaves_stuck                  # [-] true while the reeving's sheaves are in static friction (stick)
float64 model_residual              # [N] measured minus model-predicted pin-based load (innovation)
uint8 status                        # [-] estimate status (STATUS_* constants above)
