"""One sample of every custom message with a distinct value in every field (shared by the
publisher and the test that checks what the subscriber received)."""

SAMPLES = {
    "/test/vessel_motion": ("VesselMotion", {
        "header": {"stamp": {"sec": 1700000000, "nanosec": 123456789}, "frame_id": "vessel_cog"},
        "heave": 0.51, "roll": -0.012, "pitch": 0.0071, "heave_rate": 0.11, "roll_rate": -0.0021,
        "pitch_rate": 0.0013, "heave_accel": 0.031, "roll_accel": float("nan"),
        "pitch_accel": -0.00042}),
    "/test/load_pin": ("LoadPin", {
        "header": {"stamp": {"sec": 1700000001, "nanosec": 5}, "frame_id": "ps_pin_2"},
        "crane": "ps", "sensor_id": 2, "pin_force": 1471234.5}),
    "/test/crane_state": ("CraneState", {
        "header": {"stamp": {"sec": 1700000002, "nanosec": 999999999}, "frame_id": "ps"},
        "crane": "sb", "boom_angle": 1.0472, "slew_angle": -0.25, "hoist_length": 61.25,
        "winch_payout": [0.1, -0.2, 0.3, -0.4], "winch_speed": [0.01, 0.02, -0.03, 0.04]}),
    "/test/hook_load": ("HookLoadEstimate", {
        "header": {"stamp": {"sec": 1700000003, "nanosec": 7}, "frame_id": "ps"},
        "crane": "ps", "hook_load": 2.94e7, "hook_load_sigma": 1.5e5, "static_load": 2.93e7,
        "dynamic_amplification": 1.034, "plc_load": 2.80e7, "corrected_load": 2.941e7,
        "pin_wire_force_corrected": [367900.0, 368100.5], "correction_factor": 1.049,
        "winch_mode": 2, "sheaves_stuck": True, "model_residual": -1234.5, "status": 2}),
    "/test/alarm": ("HookLoadAlarm", {
        "header": {"stamp": {"sec": 1700000004, "nanosec": 11}, "frame_id": "sb"},
        "crane": "sb", "level": 2, "code": "DAF_EXCEEDED",
        "message": "dynamic amplification 1.14 above design 1.10", "value": 1.14, "limit": 1.10}),
}
