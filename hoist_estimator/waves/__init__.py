"""Sea states, spectra, random-phase synthesis, vessel RAOs and signal tools (ROS-free).

Submodules (import them directly; this file does no work):

- :mod:`~hoist_estimator.waves.spectrum`: JONSWAP / Pierson-Moskowitz (DNV-RP-C205 3.5.5),
  spectral moments, Hs = 4 sqrt(m0), S(T) (thesis eq. 2.30).
- :mod:`~hoist_estimator.waves.synthesis`: random-phase time series from a one-sided spectrum
  (thesis 2.5, 6.1), seeded ``numpy.random.Generator`` only, documented return period.
- :mod:`~hoist_estimator.waves.rao`: parametric heave/roll/pitch RAOs of a Thialf-like SSCV,
  vessel motion from waves, response spectrum and force RAO (thesis eq. 5.1, 6.1).
- :mod:`~hoist_estimator.waves.signals`: Welch PSD, 4 sigma, eq. 6.2 relative error,
  band-pass / anti-alias filters, sensor resampling (thesis 6.3), log decrement (eq. 2.17-2.18).

Angular frequencies are in rad/s and spectra in u^2 s/rad throughout; filter corners and
sampling rates are in Hz. Nothing here imports rclpy or rosbags.
"""

__all__ = ["spectrum", "synthesis", "rao", "signals"]
