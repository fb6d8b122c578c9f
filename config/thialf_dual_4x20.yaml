# hoist_estimator configuration: SSCV Thialf-like vessel, dual-crane lift, 4x20 reeving.
#
# Units are SI and every key carries its unit in its suffix (_m, _kg, _N, _rad, _s, _hz, ...);
# only keys ending in _t are in tonnes (1 t = 1000 kg). Numbers marked "thesis" come from
# "Hoist and boom wire dynamics during offshore heavy lifting" (TU Delft, 2017), in
# shared/reference; numbers marked "chosen" were missing there (figures and tables lost) and are
# chosen as physically sensible, with the reasoning next to them.
#
# Every key is required; an unknown key, a wrong type or an unphysical value is rejected with a
# message naming the key path (e.g. "cranes.ps.reeving.falls").

gravity_m_per_s2: 9.81

vessel:
  name: thialf                     # label only
  mass_kg: 1.4e8                   # chosen: Thialf at operating draught displaces ~137 000 t; the
                                   # vessel motion is prescribed, so only M_pp of eq. 5.5 uses it
  radii_of_gyration_m: [30.0, 60.0, 62.0]  # chosen: about x, y, z through the CoG: ~0.34 B,
                                   # 0.30 L, 0.31 L (LOA 201.6 m, beam 88.4 m), typical of a semi-sub

# Hoist wire: Thialf 6xK36WS IWRC (thesis Table 2.1).
wire:
  diameter_m: 0.0617               # thesis Table 2.1
  effective_area_m2: 1.939e-3      # thesis Table 2.1 (A_eff, net steel area)
  mass_per_length_kg_per_m: 16.9   # thesis Table 2.1 (weight in air)
  ea_N: 2.0e8                      # chosen: linear axial stiffness E*A_eff; E = 103 GPa (the maker's
                                   # apparent modulus, thesis 2.2) x 1939 mm2 = 2.0e8 N
  log_decrement: 0.1               # thesis 4.4: delta = 0.1 -> zeta = 1.6 % (range 0.02-0.20, Chaplin 1991)

cranes:
  ps:
    rated_capacity_t: 7100         # thesis 2.2: maximum hoist capacity with 4x20 reeving
    block_mass_kg: 236000          # thesis 2.2: main block approximately 236 t
    reeving:
      arrangement: thialf          # thialf: load pins at the dead end, far from the winches;
                                   # balder: load pins next to the winches (thesis 4.7, App. C)
      falls: 80                    # parallel falls between main fall axle and block axle:
                                   # 4 x parts per winch, a multiple of 4 (56 = 4x14 ... 80 = 4x20)
      hoist_length_m: 60.0         # chosen: boom tip (main fall axle) to main block at the start
      boom_angle_rad: 1.0472       # chosen: 60 deg above the horizontal
      measuring_segment_m: 12.8    # thesis 4.5: wire from the main fall axle to the measuring sheave
      # Wire segments in the crane structure from each drum to the main fall lead-in sheave, in
      # order, without the boom-angle dependent segment (fleeting -> boom guide sheave, thesis
      # eq. 4.17), which is inserted after the first entry.
      serial_lengths_m:
        LF: [27.5, 28.8, 20.5]              # thesis Table 4.4: L1, L3, L4 (purple part, 4 sheaves)
        RF: [31.0, 6.0, 4.0, 20.0, 20.5]    # chosen (Table 4.5 missing): L5, L7 boom guide ->
        LR: [31.0, 6.0, 4.0, 20.0, 20.5]    # crossover 1, L8 crossover 1 -> 2, L9 crossover 2 ->
                                            # boom tip lead-in, L10 (green/orange parts, 6 sheaves)
        RR: [27.5, 28.8, 20.5]              # thesis Table 4.4 mirrored (blue part)
      # eq. 4.17: L2 = sqrt((offset_x + radius cos a)^2 + (offset_z + radius sin a)^2)
      boom_segment_offset_x_m: 10.8
      boom_segment_offset_z_m: -18.0
      boom_segment_radius_m: 42.2
    sheave:                        # one sheave type throughout the reeving (thesis Table 4.2 missing)
      radius_m: 0.85               # chosen: pitch radius, D/d = 27.5 for the 61.7 mm wire
      inertia_kg_m2: 400.0         # chosen: ~1.6 t spoked steel sheave, J ~ 0.35 m R^2
      friction_radius_m: 0.0087    # chosen: arm r of M_fric = mu F_pin r (eq. 2.23). With the
                                   # thesis's tuned mu_kin 0.261 / mu_stat 0.524 this reproduces its
                                   # 5 % step at the measuring sheave (thesis 4.7); only mu*r matters.
    pins:
      beta_rad: 0.0                # chosen: half-angle between the wire and the pin's measuring
                                   # direction (eq. 3.1: F_wire = 0.5 F_pin / cos(beta))
      plc_correction_factor: 1.0   # chosen: constant C_f of the PLC (eq. 3.2; Table 3.4 missing)
      rate_hz: 10.0                # chosen: load-pin sampling rate
      noise_std_N: 2000.0          # chosen: white noise on each pin force (~0.3 % of 735 kN)
    state_rate_hz: 10.0            # chosen: crane-state (boom, hoist length, winches) rate
    # Boom and rigging in the vessel frame (origin at the vessel CoG, x forward, y to port, z up;
    # thesis 5.2.2; Tables K, 5.1-5.3 are missing). The boom angle is reeving.boom_angle_rad.
    boom:
      hinge_m: [-80.0, 30.0, 30.0] # chosen: Thialf's cranes stand at the stern corners (LOA
                                   # 201.6 m, beam 88.4 m), the boom foot ~10 m above the deck
      slew_rad: 3.37446            # chosen: 193.3 deg from +x: aft and 13.3 deg inward, so that the
                                   # PS tip is at y = +15 m and the two tips are 30 m apart
      length_m: 130.0              # chosen: hinge to tip of a 7100 t crane's main boom
      mass_kg: 1.5e6               # chosen: order of magnitude of a 130 m lattice boom
      cog_fraction: 0.45           # chosen: CoG at 0.45 L from the hinge (heavier foot)
      width_m: 12.0                # chosen: section width/depth, for the boom's inertia
    rigging:
      hook_offset_m: 5.0           # chosen: hook below the block's sheave axle (block ~10 m high)
      sling_half_spread_m: [12.0, 5.0]  # chosen: lift points at (+-12, +-5) m around the hook,
                                   # the long side along x (the load's 30 m side)
  sb:
    rated_capacity_t: 7100
    block_mass_kg: 236000
    reeving:
      arrangement: thialf
      falls: 80
      hoist_length_m: 60.0
      boom_angle_rad: 1.0472
      measuring_segment_m: 12.8
      serial_lengths_m:
        LF: [27.5, 28.8, 20.5]
        RF: [31.0, 6.0, 4.0, 20.0, 20.5]
        LR: [31.0, 6.0, 4.0, 20.0, 20.5]
        RR: [27.5, 28.8, 20.5]
      boom_segment_offset_x_m: 10.8
      boom_segment_offset_z_m: -18.0
      boom_segment_radius_m: 42.2
    sheave:
      radius_m: 0.85
      inertia_kg_m2: 400.0
      friction_radius_m: 0.0087
    pins:
      beta_rad: 0.0
      plc_correction_factor: 1.0
      rate_hz: 10.0
      noise_std_N: 2000.0
    state_rate_hz: 10.0
    boom:
      hinge_m: [-80.0, -30.0, 30.0]  # chosen: PS mirrored about the centre line
      slew_rad: 2.90872            # chosen: 166.7 deg, PS mirrored (tip at y = -15 m)
      length_m: 130.0
      mass_kg: 1.5e6
      cog_fraction: 0.45
      width_m: 12.0
    rigging:
      hook_offset_m: 5.0
      sling_half_spread_m: [12.0, 5.0]

load:
  mass_t: 6000.0                   # chosen: topside for the dual lift (thesis projects 3476-10200 t)
  rigging_mass_t: 150.0            # chosen: slings, shackles, spreader
  box_m: [30.0, 40.0, 20.0]        # chosen: the load's inertia is that of a uniform box of these
                                   # sides along x, y, z (a 6000 t topside module)
  cog_offset_m: 0.0                # chosen: dual lift, CoG on the midpoint between the hooks (equal
                                   # split); + moves it along the hook line towards the first crane
  lift_point_height_m: 10.0        # chosen: lift points on top of the box, 10 m above its CoG
  sling_height_m: 25.0             # chosen: hook 25 m above the lift points (slings ~27 deg)
  sling_ea_N: 5.0e9                # chosen: cable-laid grommet, two legs of ~0.025 m2 metallic area
                                   # at ~100 GPa (thesis App. A: each sling an in-line spring EA/L)

mru:
  rate_hz: 10.0                    # thesis 6.3 / DESIGN: MRU motion at 10 Hz

# Coupled lift model (thesis 5.1-5.4): the linear multibody model stepped by Newmark, each
# crane's hoist wire replaced by the sheave-chain reeving (force pair, eq. 5.13-5.15).
dynamics:
  time_step_s: 0.01                # chosen: Newmark step of the multibody model (unconditionally
                                   # stable; the load's heave on the hoist wires is ~0.9 s)
  reeving_time_step_s: 0.002       # chosen: sheave-chain sub-step within each coupling step; the
                                   # friction radius above was tuned at 2 ms
  hoist_tangent_fraction: 1.0      # chosen: k_t = this x the reeving's frictionless k_eq stays in the
                                   # implicit matrices, only F_reeving - T0 - k_t dL - b_t dL' is
                                   # explicit (stable within ~30 % of the true stiffness)
  sling_damping_ratio: 0.015       # thesis 5.3: LiftDyn's uniform 1.5 % of critical
  boom_damping_ratio: 0.015        # thesis 5.3: 1.5 % (boom on its boom wires, boom_flexibility)
  pendulum_damping_ratio: 0.015    # thesis 5.3: 1.5 % for the swing modes (lateral dashpots)

# Switchable model features (stable names, DESIGN.md). `enabled` lists those the model runs with;
# every effect's parameters are always given, so switching one on needs no other edit.
effects:
  enabled: [sheave_friction]
  sheave_friction:
    mu_kin: 0.261                  # thesis 4.7: tuned kinetic friction factor
    mu_stat: 0.524                 # thesis 4.7: tuned static friction factor
    stribeck_lambda_s_per_m: 1000.0  # thesis eq. 2.20: lambda; v is the wire speed over the sheave
  nonlinear_wire_stiffness:
    # EA(eps) = c1 + c2 eps + c3 eps^2 [N] (thesis eq. 2.5). Figure 2.7 is missing: chosen so that
    # EA rises from 1.2e8 N for a slack-settled rope to its 2.0e8 N plateau at eps = 0.5 %
    # (about the 1000 kN MWL, eq. 2.4) with zero slope there; held at the plateau above it.
    ea_poly_N: [1.2e8, 3.2e10, -3.2e12]
  block_rotation:
    block_inertia_kg_m2: 2.0e6     # chosen: roll inertia of the 236 t block, radius of gyration ~3 m
    pin_lever_arm_m: 1.5           # chosen: offset of each equalizer's falls from the block centre
  sensor_dynamics:
    time_constant_s: 0.5           # chosen: first-order low-pass (anti-alias) of the pin amplifier
    latency_s: 0.2                 # chosen: transport delay PLC -> network
  pin_calibration:
    sensor_id: 1                   # which pin is off
    scale: 1.0                     # multiplicative error (1.0 = calibrated)
    offset_N: 0.0                  # additive error
  wire_damping:
    log_decrement_factor: 1.0      # actual delta / nominal delta (1.0 = nominal)
  boom_flexibility:
    boom_wire_ea_N: 2.0e8          # chosen: boom (luffing) wire, same rope as the hoist wire
    boom_wire_length_m: 3650.0     # thesis Table 2.1: installed boom wire length (2 x 3650 m)
    boom_wire_parts: 24            # chosen: parallel parts in the luffing reeving
    boom_wire_arm_m: 55.0          # chosen: lever arm of the boom-wire line about the hinge (A-frame
                                   # top ~60 m above the hinge, boom at 60 deg)

alarms:
  overload_fraction: 1.0           # OVERLOAD when hook load > fraction x rated capacity
  overload_clear_fraction: 0.98    # ... and clears below this fraction (hysteresis)
  daf_design: 1.10                 # DAF_EXCEEDED above this (offshore lift tables, loads > 2500 t)
  daf_window_s: 60.0               # window of the dynamic amplification factor
  slack_min_tension_N: 20000.0     # SLACK_WIRE when a fall is below this tension
  sensor_disagree_fraction: 0.05   # SENSOR_DISAGREE when the pins differ by more than the model
                                   # explains plus this fraction of the static load
  sensor_stale_timeout_s: 2.0      # SENSOR_STALE when an input is older than this
  divergence_sigma: 4.0            # MODEL_DIVERGENCE when |residual| > this many sigma ...
  divergence_time_s: 10.0          # ... for this long
  latch_time_s: 3.0                # an alarm stays raised at least this long (no chatter)
