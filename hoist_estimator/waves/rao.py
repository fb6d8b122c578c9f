"""Motion RAOs of a semi-submersible crane vessel, vessel motion from waves, force RAO (eq. 5.1).

Conventions (REP-103 body axes at the vessel's centre of gravity, x forward, y to port, z up):

- heave z [m], up positive; roll phi [rad] about +x, positive = port side up (starboard down);
  pitch theta [rad] about +y, positive = bow down.
- Wave heading beta [rad]: the direction the waves *travel towards*, measured from the bow
  (+x) counter-clockwise (towards +y): beta = 0 following seas, pi/2 waves travelling to port
  (from starboard), pi head seas (DNV/WAMIT convention). The elevation of one component is
  ``eta(x, y, t) = Re(A exp(i (omega t - k (x cos beta + y sin beta))))``, k = omega^2/g (deep
  water), and the motions are ``Re(H(omega) A exp(i omega t))``.
- In the long-wave limit the vessel follows the surface: heave -> eta, roll -> d eta/dy =
  Re(-i k sin(beta) A e^{i omega t}), pitch -> -d eta/dx = Re(+i k cos(beta) A e^{i omega t}).
  Hence roll vanishes in head/following seas and pitch in beam seas.

Parametric model of :class:`SemiSubRAO` (all numbers *chosen* for a Thialf-like SSCV at
operating draught; the thesis has no RAO tables, replace them with diffraction-analysis RAOs
when available; any object with the same three methods can be passed instead)::

    r = omega T_n / (2 pi),  D(omega) = 1 / (1 - r^2 + 2 i zeta r)          (one-DOF oscillator)
    F(omega) = exp(-k d)                      (pressure decay to pontoon depth d: short waves)
    heave:  H_z  = F D_z                                                        [m/m]
    roll:   H_phi   = -i k sin(beta) F (1 + kappa r^2) D_phi                    [rad/m]
    pitch:  H_theta = +i k cos(beta) F (1 + kappa r^2) D_theta                  [rad/m]

- heave natural period 20 s, damping ratio 0.20: |H_z| -> 1 for long periods, resonance peak
  2.1 m/m at 21 s (limited by the damping), 0.14 m/m at 10 s, 0.05 m/m at 8 s;
- roll 55 s and pitch 50 s natural periods, damping ratio 0.10 (semi-submersibles: small
  water-plane stiffness, natural periods of roughly 40-60 s, far above the wave periods);
- kappa = 0.1: well above resonance the rotation tends to kappa x wave slope (the dynamic
  pressure on pontoons and columns, not the water-plane stiffness, then drives it); beam-sea
  roll about 0.14 deg/m at 10 s;
- d = 20 m, about the pontoon centre depth of a 26-27 m draught.

The heave cancellation period of real semi-submersibles (column and pontoon forces in
anti-phase) and surge/sway/yaw are not modelled (the thesis imposes heave, roll, pitch only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Protocol

import numpy as np
from scipy import signal as sps

from hoist_estimator.errors import InputError
from hoist_estimator.waves import _checks
from hoist_estimator.waves.signals import _default_nperseg
from hoist_estimator.waves.synthesis import WaveComponents, synthesize_harmonics

__all__ = [
    "MotionRAO",
    "SemiSubRAO",
    "VesselMotionSeries",
    "vessel_motion_from_waves",
    "response_spectrum",
    "ForceRAO",
    "force_rao",
]


class MotionRAO(Protocol):
    """Anything that gives complex heave/roll/pitch RAOs per unit wave amplitude."""

    def heave(self, omega: object) -> np.ndarray:
        """Heave RAO, shape (n,), complex [m/m], at ``omega`` [rad/s]."""
        ...

    def roll(self, omega: object, heading: float) -> np.ndarray:
        """Roll RAO, shape (n,), complex [rad/m], for wave heading ``heading`` [rad]."""
        ...

    def pitch(self, omega: object, heading: float) -> np.ndarray:
        """Pitch RAO, shape (n,), complex [rad/m], for wave heading ``heading`` [rad]."""
        ...


def _one_dof(omega: np.ndarray, period: float, zeta: float) -> np.ndarray:
    r = omega * period / (2.0 * math.pi)
    return 1.0 / (1.0 - r * r + 2j * zeta * r)


@dataclass(frozen=True)
class SemiSubRAO:
    """Parametric heave/roll/pitch RAOs of a Thialf-like semi-submersible crane vessel.

    The equations and the reasoning behind the default (chosen) numbers are in the module
    docstring of :mod:`hoist_estimator.waves.rao`.

    Attributes
    ----------
    heave_period : float, [s]
        Heave natural period (chosen 20 s).
    heave_damping_ratio : float, [-]
        Heave damping ratio (chosen 0.20).
    roll_period : float, [s]
        Roll natural period (chosen 55 s).
    roll_damping_ratio : float, [-]
        Roll damping ratio (chosen 0.10).
    pitch_period : float, [s]
        Pitch natural period (chosen 50 s).
    pitch_damping_ratio : float, [-]
        Pitch damping ratio (chosen 0.10).
    short_wave_fraction : float, [-]
        kappa: rotation / wave slope well above the natural frequency (chosen 0.1).
    excitation_depth : float, [m]
        d of the short-wave decay exp(-k d) (chosen 20 m, pontoon depth).
    gravity : float, [m/s^2]
    """

    heave_period: float = 20.0
    heave_damping_ratio: float = 0.20
    roll_period: float = 55.0
    roll_damping_ratio: float = 0.10
    pitch_period: float = 50.0
    pitch_damping_ratio: float = 0.10
    short_wave_fraction: float = 0.1
    excitation_depth: float = 20.0
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("short_wave_fraction", "excitation_depth"):
                _checks.nonnegative(f.name, value)
            else:
                _checks.positive(f.name, value)
        for name in ("heave_damping_ratio", "roll_damping_ratio", "pitch_damping_ratio"):
            if getattr(self, name) >= 1.0:
                raise InputError(f"{name} must be < 1 (underdamped), got {getattr(self, name)!r}")

    def _omega(self, omega: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = _checks.finite_array("omega", omega)
        if np.any(w < 0.0):
            raise InputError("omega must be >= 0 rad/s")
        k = w * w / self.gravity
        return w, k, np.exp(-k * self.excitation_depth)

    def heave(self, omega: object) -> np.ndarray:
        """Heave RAO H_z = exp(-k d) / (1 - r^2 + 2 i zeta r).

        Parameters
        ----------
        omega : array_like, shape (n,), [rad/s]

        Returns
        -------
        H : ndarray, shape (n,), complex, [m/m]
            Heave per unit wave amplitude at the CoG; H(0) = 1.
        """
        w, _, f = self._omega(omega)
        return f * _one_dof(w, self.heave_period, self.heave_damping_ratio)

    def roll(self, omega: object, heading: float) -> np.ndarray:
        """Roll RAO H_phi = -i k sin(beta) exp(-k d) (1 + kappa r^2) / (1 - r^2 + 2 i zeta r).

        Parameters
        ----------
        omega : array_like, shape (n,), [rad/s]
        heading : float, [rad]
            Wave heading beta (module docstring); zero roll for beta = 0 or pi.

        Returns
        -------
        H : ndarray, shape (n,), complex, [rad/m]
        """
        w, k, f = self._omega(omega)
        beta = _checks.finite_scalar("heading", heading)
        r = w * self.roll_period / (2.0 * math.pi)
        gain = k * f * (1.0 + self.short_wave_fraction * r * r)
        return -1j * math.sin(beta) * gain * _one_dof(w, self.roll_period, self.roll_damping_ratio)

    def pitch(self, omega: object, heading: float) -> np.ndarray:
        """Pitch RAO H_theta = +i k cos(beta) exp(-k d) (1 + kappa r^2) / (1 - r^2 + 2 i zeta r).

        Parameters
        ----------
        omega : array_like, shape (n,), [rad/s]
        heading : float, [rad]
            Wave heading beta (module docstring); zero pitch for beta = +-pi/2.

        Returns
        -------
        H : ndarray, shape (n,), complex, [rad/m]
        """
        w, k, f = self._omega(omega)
        beta = _checks.finite_scalar("heading", heading)
        r = w * self.pitch_period / (2.0 * math.pi)
        gain = k * f * (1.0 + self.short_wave_fraction * r * r)
        return 1j * math.cos(beta) * gain * _one_dof(w, self.pitch_period, self.pitch_damping_ratio)


@dataclass(frozen=True)
class VesselMotionSeries:
    """Heave/roll/pitch time series at the CoG, the fields of ``VesselMotion.msg``.

    Attributes
    ----------
    t : ndarray, shape (N,), [s]
    heave, heave_rate, heave_accel : ndarray, shape (N,), [m], [m/s], [m/s^2]
        Up positive.
    roll, roll_rate, roll_accel : ndarray, shape (N,), [rad], [rad/s], [rad/s^2]
        Port side up positive (REP-103).
    pitch, pitch_rate, pitch_accel : ndarray, shape (N,), [rad], [rad/s], [rad/s^2]
        Bow down positive (REP-103).
    """

    t: np.ndarray
    heave: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    heave_rate: np.ndarray
    roll_rate: np.ndarray
    pitch_rate: np.ndarray
    heave_accel: np.ndarray
    roll_accel: np.ndarray
    pitch_accel: np.ndarray


def vessel_motion_from_waves(
    waves: WaveComponents,
    heading: float,
    dt: float,
    n_samples: int,
    rao: MotionRAO | None = None,
    t0: float = 0.0,
) -> VesselMotionSeries:
    """Heave, roll, pitch and their rates and accelerations from wave components and RAOs.

    Each wave component c_k = a_k exp(i phi_k) gives the motion component H(omega_k) c_k (RAO
    amplitude *and* phase applied, as the thesis does for its force trace in 6.1); rates and
    accelerations are the exact derivatives, multiplied by i omega_k and -omega_k^2.

    Parameters
    ----------
    waves : WaveComponents
        Wave-elevation components at the CoG [m] (e.g. from
        :func:`~hoist_estimator.waves.synthesis.wave_components`).
    heading : float, [rad]
        Wave heading beta (module docstring: pi = head seas, pi/2 = beam seas).
    dt : float, [s]
        Sample interval, > 0.
    n_samples : int
        Number of samples N.
    rao : MotionRAO, optional
        Default :class:`SemiSubRAO` ().
    t0 : float, [s]
        Time of the first sample.

    Returns
    -------
    VesselMotionSeries
    """
    if not isinstance(waves, WaveComponents):
        raise InputError(f"waves must be WaveComponents, got {type(waves).__name__}")
    model = SemiSubRAO() if rao is None else rao
    beta = _checks.finite_scalar("heading", heading)
    w = waves.omega
    c = waves.complex_amplitude
    h = np.vstack([model.heave(w), model.roll(w, beta), model.pitch(w, beta)]) * c  # (3, n)
    iw = 1j * w
    coeffs = np.vstack([h, h * iw, h * iw * iw])                                     # (9, n)
    x = synthesize_harmonics(w, coeffs, dt, n_samples, t0)
    t = _checks.finite_scalar("t0", t0) + np.arange(x.shape[1]) * float(dt)
    return VesselMotionSeries(
        t=t, heave=x[0], roll=x[1], pitch=x[2],
        heave_rate=x[3], roll_rate=x[4], pitch_rate=x[5],
        heave_accel=x[6], roll_accel=x[7], pitch_accel=x[8],
    )


def response_spectrum(s: object, rao: object) -> np.ndarray:
    """Response spectrum S_resp = S_zeta |RAO|^2, thesis eq. 5.1 / 6.1.

    Parameters
    ----------
    s : array_like, shape (n,), [m^2 s/rad]
        Wave spectrum at the frequencies of ``rao``.
    rao : array_like, shape (n,), complex, [v/m]
        RAO (motion or force) at the same frequencies.

    Returns
    -------
    S_resp : ndarray, shape (n,), [v^2 s/rad]
    """
    s_ = _checks.finite_array("S", s)
    h = np.asarray(rao, dtype=np.complex128)
    if h.shape != s_.shape:
        raise InputError(f"rao must have shape {s_.shape}, got {h.shape}")
    if not np.all(np.isfinite(h)):
        raise InputError("rao has a non-finite entry")
    return s_ * np.abs(h) ** 2


@dataclass(frozen=True)
class ForceRAO:
    """Transfer from an applied to a measured force estimated from two time series.

    Attributes
    ----------
    omega : ndarray, shape (m,), [rad/s]
    rao : ndarray, shape (m,), complex, [-]
        H1 = S_am / S_aa (NaN where S_aa = 0); ``abs(rao)`` is the amplitude ratio
        measured/applied of thesis 6.1 (Figure 6.9), ``angle(rao)`` the phase of the measured
        force relative to the applied one (-omega tau for a delay tau).
    coherence : ndarray, shape (m,), [-]
        |S_am|^2 / (S_aa S_mm), in [0, 1]; trust ``rao`` where it is close to 1.
    """

    omega: np.ndarray
    rao: np.ndarray
    coherence: np.ndarray


def force_rao(
    applied: object,
    measured: object,
    fs: float,
    nperseg: int | None = None,
    overlap: float = 0.75,
) -> ForceRAO:
    """Force RAO between an applied and a measured force from cross-spectra (thesis 6.1, eq. 5.1).

    H1 estimator ``S_am(omega) / S_aa(omega)`` with Welch-averaged auto and cross spectra
    (Hann window, constant detrend), unbiased by noise on the measured signal.

    Parameters
    ----------
    applied : array_like, shape (N,), [N]
        Applied force (e.g. hook force without friction).
    measured : array_like, shape (N,), [N]
        Measured force on the same time grid (e.g. at the measuring sheave).
    fs : float, [Hz]
        Sampling rate, > 0.
    nperseg : int, optional
        Samples per segment; default as :func:`~hoist_estimator.waves.signals.welch_psd`.
    overlap : float
        Segment overlap fraction in [0, 1).

    Returns
    -------
    ForceRAO
    """
    a = _checks.finite_array("applied", applied, min_size=2)
    m = _checks.finite_array("measured", measured, min_size=2)
    _checks.same_shape("applied", a, "measured", m)
    fs_ = _checks.positive("fs", fs)
    if nperseg is None:
        seg = _default_nperseg(a.size)
    else:
        seg = _checks.positive_int("nperseg", nperseg, 2)
    if seg > a.size:
        raise InputError(f"nperseg must be <= len(applied) = {a.size}, got {seg}")
    ov = _checks.finite_scalar("overlap", overlap)
    if not 0.0 <= ov < 1.0:
        raise InputError(f"overlap must be in [0, 1), got {ov!r}")
    kw = dict(fs=fs_, window="hann", nperseg=seg, noverlap=int(round(ov * seg)),
              detrend="constant", scaling="density")
    f, s_aa = sps.welch(a, **kw)
    _, s_mm = sps.welch(m, **kw)
    _, s_am = sps.csd(a, m, **kw)
    ok = s_aa > 0.0
    h = np.full(f.shape, np.nan + 0j)
    h[ok] = s_am[ok] / s_aa[ok]
    coh = np.full(f.shape, np.nan)
    both = ok & (s_mm > 0.0)
    coh[both] = np.abs(s_am[both]) ** 2 / (s_aa[both] * s_mm[both])
    return ForceRAO(omega=2.0 * math.pi * f, rao=h, coherence=coh)
