"""Random-phase synthesis of time series from a one-sided spectrum (thesis 2.5 and 6.1).

The thesis builds its wave trains "by doing an IFFT with a random phase" so that the variance
of the trace equals m0 of the spectrum (section 6.1; amplitude/phase of a harmonic, eq.
2.27-2.28). Here the same superposition is written as a sum of harmonics::

    eta(t) = sum_k a_k cos(omega_k t + phi_k),   a_k = sqrt(2 S(omega_k) d_omega_k)

with phases phi_k uniform in [0, 2 pi) drawn from a caller-supplied, seeded
:class:`numpy.random.Generator` (no global RNG). Then sum a_k^2/2 = sum S d_omega -> m0.

Return period. On an equidistant grid whose frequencies are integer multiples of d_omega the
series is exactly periodic with the return period T_rep = 2 pi / d_omega (the IFFT case).
Two grids avoid a repetition inside a record of duration D:

- :func:`frequency_grid_for_duration` (recommended for a record of known length, the thesis's
  IFFT construction): d_omega = 2 pi / D, so T_rep = D exactly. The components are then
  orthogonal over the record and its variance equals sum a_k^2/2 (-> m0) to rounding.
- :func:`frequency_grid` with ``rng``: every frequency jittered uniformly over its whole bin,
  so the frequencies are incommensurate and the series has no period at all (x(t) and
  x(t + 2 pi/d_omega) are uncorrelated). The price: neighbouring components are no longer
  orthogonal over the record, so a 3 h record's variance scatters by about 2 % (1 sigma,
  measured over 16 seeds for JONSWAP Tp 10 s) around m0 (unbiased; a Gaussian sea with random
  amplitudes would scatter more). Use it for records of open length, with
  ``n_components >= n_components_for_duration(D, ...)``.

Evaluation is vectorised: on a uniform time grid ``t_j = t0 + j dt`` the series is cut into
blocks of L samples and ``exp(i w (t_b + j dt)) = exp(i w t_b) exp(i w j dt)``, so each block is
one column of a matrix product (BLAS), O(N n) multiply-adds but only O(L n + N n / L)
exponentials (L ~ sqrt(N)), with every matrix bounded by ``_BLOCK_ELEMENTS`` entries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hoist_estimator.errors import InputError
from hoist_estimator.waves import _checks

__all__ = [
    "WaveComponents",
    "frequency_grid",
    "frequency_grid_for_duration",
    "n_components_for_duration",
    "return_period",
    "wave_components",
    "synthesize",
    "synthesize_harmonics",
    "evaluate",
]

# Largest number of complex entries of one block matrix (16 MiB of complex128).
_BLOCK_ELEMENTS = 1 << 20


@dataclass(frozen=True)
class WaveComponents:
    """Discrete harmonic components of a random sea (or of any linear response to it).

    The represented signal is ``x(t) = sum_k amplitude_k cos(omega_k t + phase_k)``.

    Attributes
    ----------
    omega : ndarray, shape (n,), [rad/s]
        Component angular frequencies, > 0.
    amplitude : ndarray, shape (n,), [u] (u = m for the wave elevation)
        Component amplitudes, >= 0.
    phase : ndarray, shape (n,), [rad]
        Component phases.
    d_omega : ndarray, shape (n,), [rad/s]
        Bin widths the components stand for (used by :attr:`variance` checks and spectra).
    """

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    d_omega: np.ndarray

    def __post_init__(self) -> None:
        w = _checks.finite_array("omega", self.omega)
        a = _checks.finite_array("amplitude", self.amplitude)
        p = _checks.finite_array("phase", self.phase)
        dw = _checks.finite_array("d_omega", self.d_omega)
        for name, arr in (("amplitude", a), ("phase", p), ("d_omega", dw)):
            _checks.same_shape("omega", w, name, arr)
        if np.any(w <= 0.0):
            raise InputError("omega of the components must be > 0 rad/s")
        if np.any(a < 0.0):
            raise InputError("amplitude of the components must be >= 0")
        if np.any(dw <= 0.0):
            raise InputError("d_omega of the components must be > 0 rad/s")
        for name, arr in (("omega", w), ("amplitude", a), ("phase", p), ("d_omega", dw)):
            arr = arr.copy()                     # own the data: the caller's arrays stay writable
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def complex_amplitude(self) -> np.ndarray:
        """c_k = a_k exp(i phi_k), shape (n,), [u]; x(t) = Re sum c_k exp(i omega_k t)."""
        return self.amplitude * np.exp(1j * self.phase)

    @property
    def variance(self) -> float:
        """Variance of the represented signal over a long record, sum a_k^2 / 2 [u^2]."""
        return float(0.5 * np.sum(self.amplitude ** 2))

    def spectrum(self) -> np.ndarray:
        """Discrete one-sided spectral density a_k^2 / (2 d_omega_k), shape (n,), [u^2 s/rad]."""
        return 0.5 * self.amplitude ** 2 / self.d_omega

    def with_transfer(self, transfer: object) -> "WaveComponents":
        """Components of the linear response y = H x, with H a complex transfer per component.

        Parameters
        ----------
        transfer : array_like, shape (n,), complex, [v/u]
            H(omega_k), e.g. an RAO. Response amplitude |H| a_k, phase phi_k + arg H.

        Returns
        -------
        WaveComponents
            Same frequencies and bins, amplitudes in [v].
        """
        h = np.asarray(transfer, dtype=np.complex128)
        if h.shape != self.omega.shape:
            raise InputError(f"transfer must have shape {self.omega.shape}, got {h.shape}")
        if not np.all(np.isfinite(h)):
            raise InputError("transfer has a non-finite entry")
        return WaveComponents(
            omega=self.omega.copy(),
            amplitude=self.amplitude * np.abs(h),
            phase=self.phase + np.angle(h),
            d_omega=self.d_omega.copy(),
        )


def frequency_grid(
    omega_min: float,
    omega_max: float,
    n_components: int,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Frequency grid of equal bins for :func:`wave_components`.

    ``d_omega = (omega_max - omega_min) / n_components``. Without ``rng`` the frequencies are
    integer multiples ``k d_omega`` (k starting at ``max(1, round(omega_min/d_omega))``), so the
    synthesized series is exactly periodic with the return period ``2 pi / d_omega``
    (the band may shift by less than one bin). With ``rng`` every frequency is moved by a uniform
    random offset in ``[-d_omega/2, d_omega/2)``: the frequencies are then incommensurate and
    the series does not repeat (it draws ``n_components`` numbers from ``rng`` before
    :func:`wave_components` draws its phases). See the module docstring for the variance
    scatter this costs; for a record of known length prefer :func:`frequency_grid_for_duration`.

    Parameters
    ----------
    omega_min, omega_max : float, [rad/s]
        Band to discretise, 0 <= omega_min < omega_max.
    n_components : int
        Number of bins, >= 1.
    rng : numpy.random.Generator, optional
        Seeded generator for the jitter.

    Returns
    -------
    omega : ndarray, shape (n_components,), [rad/s]
        Component frequencies, > 0, increasing.
    d_omega : ndarray, shape (n_components,), [rad/s]
        Bin widths (all equal).
    """
    lo = _checks.nonnegative("omega_min", omega_min)
    hi = _checks.positive("omega_max", omega_max)
    if hi <= lo:
        raise InputError(f"omega_max must be > omega_min, got {hi!r} <= {lo!r}")
    n = _checks.positive_int("n_components", n_components)
    dw = (hi - lo) / n
    k0 = max(1, int(round(lo / dw)))
    omega = (k0 + np.arange(n, dtype=np.float64)) * dw
    if rng is not None:
        _checks.generator("rng", rng)
        omega = omega + dw * (rng.random(n) - 0.5)
    return omega, np.full(n, dw)


def frequency_grid_for_duration(
    duration: float, omega_min: float, omega_max: float
) -> tuple[np.ndarray, np.ndarray]:
    """Grid of the multiples of d_omega = 2 pi / duration in [omega_min, omega_max].

    The series synthesized on it repeats exactly after ``duration`` (its return period) and
    not before; over one record of that length the components are orthogonal, so the record's
    variance is exactly sum a_k^2 / 2.

    Parameters
    ----------
    duration : float, [s]
        Record length D = return period, > 0.
    omega_min, omega_max : float, [rad/s]
        Band, 0 <= omega_min < omega_max, at least one multiple of 2 pi / D inside.

    Returns
    -------
    omega : ndarray, shape (n,), [rad/s]
        k 2 pi / D for ceil(omega_min D / 2 pi) <= k <= floor(omega_max D / 2 pi), k >= 1.
    d_omega : ndarray, shape (n,), [rad/s]
        2 pi / D for every component.
    """
    d = _checks.positive("duration", duration)
    lo = _checks.nonnegative("omega_min", omega_min)
    hi = _checks.positive("omega_max", omega_max)
    if hi <= lo:
        raise InputError(f"omega_max must be > omega_min, got {hi!r} <= {lo!r}")
    dw = 2.0 * math.pi / d
    k_lo = max(1, int(math.ceil(lo / dw - 1e-9)))
    k_hi = int(math.floor(hi / dw + 1e-9))
    if k_hi < k_lo:
        raise InputError(f"no multiple of 2 pi / duration = {dw!r} rad/s in [{lo!r}, {hi!r}]")
    omega = np.arange(k_lo, k_hi + 1, dtype=np.float64) * dw
    return omega, np.full(omega.size, dw)


def n_components_for_duration(duration: float, omega_min: float, omega_max: float) -> int:
    """Smallest number of equal bins on [omega_min, omega_max] with 2 pi / d_omega >= duration.

    Parameters
    ----------
    duration : float, [s]
        Record length that must not contain a repetition, > 0.
    omega_min, omega_max : float, [rad/s]
        Band, 0 <= omega_min < omega_max.

    Returns
    -------
    n : int
        ``ceil(duration (omega_max - omega_min) / (2 pi))``, at least 1.
    """
    d = _checks.positive("duration", duration)
    lo = _checks.nonnegative("omega_min", omega_min)
    hi = _checks.positive("omega_max", omega_max)
    if hi <= lo:
        raise InputError(f"omega_max must be > omega_min, got {hi!r} <= {lo!r}")
    return max(1, int(math.ceil(d * (hi - lo) / (2.0 * math.pi) - 1e-9)))


def return_period(d_omega: float) -> float:
    """Return period 2 pi / d_omega of a series on an equidistant grid of multiples of d_omega.

    Parameters
    ----------
    d_omega : float, [rad/s]
        Bin width, > 0.

    Returns
    -------
    T_rep : float, [s]
    """
    return 2.0 * math.pi / _checks.positive("d_omega", d_omega)


def wave_components(
    omega: object, s: object, d_omega: object, rng: np.random.Generator
) -> WaveComponents:
    """Random-phase components of a one-sided spectrum: a_k = sqrt(2 S(omega_k) d_omega_k).

    Parameters
    ----------
    omega : array_like, shape (n,), [rad/s]
        Component frequencies, > 0 (e.g. from :func:`frequency_grid`).
    s : array_like, shape (n,), [u^2 s/rad]
        Spectral density at ``omega`` (e.g. :func:`~hoist_estimator.waves.spectrum.jonswap`).
    d_omega : array_like or float, shape (n,) or (), [rad/s]
        Bin widths, > 0.
    rng : numpy.random.Generator
        Seeded generator; ``n`` phases are drawn with ``rng.uniform(0, 2 pi, n)``.

    Returns
    -------
    WaveComponents
        Amplitudes [u], phases [rad].
    """
    w = _checks.finite_array("omega", omega)
    s_ = _checks.finite_array("S", s)
    _checks.same_shape("omega", w, "S", s_)
    if np.any(s_ < 0.0):
        raise InputError("S must be >= 0")
    dw = _checks.finite_array("d_omega", np.atleast_1d(d_omega))
    if dw.size == 1:
        dw = np.full(w.shape, dw[0])
    _checks.same_shape("omega", w, "d_omega", dw)
    gen = _checks.generator("rng", rng)
    if np.any(dw <= 0.0):
        raise InputError("d_omega must be > 0 rad/s")
    phase = gen.uniform(0.0, 2.0 * math.pi, w.size)
    return WaveComponents(omega=w, amplitude=np.sqrt(2.0 * s_ * dw), phase=phase, d_omega=dw)


def synthesize_harmonics(
    omega: object, coefficients: object, dt: float, n_samples: int, t0: float = 0.0
) -> np.ndarray:
    """Sums x_m(t_j) = Re sum_k c_mk exp(i omega_k t_j) on a uniform grid t_j = t0 + j dt.

    Several signals sharing the frequencies (e.g. a motion, its rate and acceleration) are
    summed together so the exponentials are computed once.

    Parameters
    ----------
    omega : array_like, shape (n,), [rad/s]
        Frequencies.
    coefficients : array_like, shape (m, n) or (n,), complex, [u]
        Complex amplitudes c_mk.
    dt : float, [s]
        Sample interval, > 0.
    n_samples : int
        Number of samples N, >= 1.
    t0 : float, [s]
        Time of the first sample.

    Returns
    -------
    x : ndarray, shape (m, N) (or (N,) for 1-D ``coefficients``), [u]
    """
    w = _checks.finite_array("omega", omega)
    c = np.asarray(coefficients, dtype=np.complex128)
    one_d = c.ndim == 1
    c = np.atleast_2d(c)
    if c.ndim != 2 or c.shape[1] != w.size:
        raise InputError(
            f"coefficients must have shape (m, {w.size}), got {np.shape(coefficients)}"
        )
    if not np.all(np.isfinite(c)):
        raise InputError("coefficients has a non-finite entry")
    dt_ = _checks.positive("dt", dt)
    n_out = _checks.positive_int("n_samples", n_samples)
    t0_ = _checks.finite_scalar("t0", t0)

    # Blocks of L ~ sqrt(N) samples minimise the exponentials (L n + N n / L); frequencies and
    # block starts are chunked so that no matrix exceeds _BLOCK_ELEMENTS entries.
    block = int(min(n_out, max(64, 2 ** round(math.log2(math.sqrt(n_out))))))
    n_freq = max(1, min(w.size, _BLOCK_ELEMENTS // block))
    n_blocks = -(-n_out // block)
    n_group = max(1, _BLOCK_ELEMENTS // n_freq)
    j = np.arange(block, dtype=np.float64) * dt_
    out = np.zeros((c.shape[0], n_blocks * block))
    for f0 in range(0, w.size, n_freq):
        wf, cf = w[f0:f0 + n_freq], c[:, f0:f0 + n_freq]
        inner = np.exp(1j * np.outer(j, wf))                          # (L, nf)
        inner_re, inner_im = inner.real.copy(), inner.imag.copy()
        for b0 in range(0, n_blocks, n_group):
            b1 = min(n_blocks, b0 + n_group)
            starts = t0_ + np.arange(b0, b1, dtype=np.float64) * (block * dt_)
            phasor = np.exp(1j * np.outer(wf, starts))                # (nf, nb)
            for m in range(c.shape[0]):
                cb = cf[m][:, None] * phasor
                # x[b L + j] += sum_k Re(c_k exp(i w_k (t_b + j dt))), with
                # Re(inner @ cb) = Re(inner) Re(cb) - Im(inner) Im(cb):
                x = inner_re @ cb.real - inner_im @ cb.imag           # (L, nb)
                out[m, b0 * block:b1 * block] += x.T.reshape(-1)
    out = out[:, :n_out]
    return out[0] if one_d else out


def synthesize(
    components: WaveComponents, dt: float, n_samples: int, t0: float = 0.0, derivative: int = 0
) -> np.ndarray:
    """Time series of the components on a uniform grid, or its first/second time derivative.

    ``x(t) = sum a_k cos(omega_k t + phi_k)``; derivative p multiplies each complex amplitude
    by ``(i omega_k)^p``.

    Parameters
    ----------
    components : WaveComponents
        Amplitudes [u].
    dt : float, [s]
        Sample interval, > 0.
    n_samples : int
        Number of samples N, >= 1.
    t0 : float, [s]
        Time of the first sample.
    derivative : {0, 1, 2}
        Order of the time derivative.

    Returns
    -------
    x : ndarray, shape (N,), [u / s^derivative]
    """
    c = _derivative_coefficients(components, derivative)
    return synthesize_harmonics(components.omega, c, dt, n_samples, t0)


def evaluate(components: WaveComponents, t: object, derivative: int = 0) -> np.ndarray:
    """Evaluate the components at arbitrary times (chunked direct sum).

    Parameters
    ----------
    components : WaveComponents
    t : array_like, shape (N,), [s]
        Times, finite, any order.
    derivative : {0, 1, 2}
        Order of the time derivative.

    Returns
    -------
    x : ndarray, shape (N,), [u / s^derivative]
    """
    c = _derivative_coefficients(components, derivative)
    tt = _checks.finite_array("t", t, min_size=0)
    w = components.omega
    out = np.empty(tt.size)
    chunk = max(1, _BLOCK_ELEMENTS // max(1, w.size))
    for start in range(0, tt.size, chunk):
        seg = tt[start:start + chunk]
        out[start:start + chunk] = (np.exp(1j * np.outer(seg, w)) @ c).real
    return out


def _derivative_coefficients(components: WaveComponents, derivative: int) -> np.ndarray:
    if not isinstance(components, WaveComponents):
        raise InputError(f"components must be WaveComponents, got {type(components).__name__}")
    if isinstance(derivative, bool) or derivative not in (0, 1, 2):
        raise InputError(f"derivative must be 0, 1 or 2, got {derivative!r}")
    return components.complex_amplitude * (1j * components.omega) ** int(derivative)
