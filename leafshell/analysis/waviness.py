"""Waves along the free edges: dominant wavelength, count and amplitude."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from .frame import centreline_frames, rigid_align
from .sample import edge_nodes

#: degree of the smooth polynomial removed from the edge signal before the spectrum
SMOOTH_DEGREE = 4
#: the FFT is zero-padded to at least this many times the signal length
PAD = 8
#: a peak below this fraction of W is numerical zero: no waves
ZERO_AMPLITUDE = 1e-9


@dataclass
class Waviness:
    """Dominant edge wave.

    Attributes:
        n_waves: edge length / wavelength (dimensionless, fractional; 0 if no waves).
        wavelength: along the parameter x (length; inf if no waves).
        amplitude: half peak-to-trough of the dominant wave, normal to the lamina (length).
        spectrum_freq: frequencies (1/length) of the one-sided amplitude spectrum of the
            detrended edge signal.
        spectrum_amp: its amplitudes (length), scaled so that A sin(2 pi f x) shows a peak
            of height A.
    """

    n_waves: float
    wavelength: float
    amplitude: float
    spectrum_freq: np.ndarray
    spectrum_amp: np.ndarray


def _smooth(x, values, degree=SMOOTH_DEGREE):
    """Least-squares polynomial of ``degree`` in x through values (m,) or (m, k)."""
    xi = (x - (x[0] + x[-1]) / 2) / ((x[-1] - x[0]) / 2)
    return P.polyval(xi, P.polyfit(xi, values, degree)).T


def edge_signal(sample, side=+1):
    """Out-of-plane offset of the edge y = side*W/2 along the parameter x.

    At each station x_i the edge point is taken relative to the midvein point, in the
    midvein's cross-section frame (lateral B, normal N), and projected on the normal of the
    lamina at the edge (the in-section direction normal to d phi/dy there, d phi/dy smoothed
    by a degree-4 fit so that the waves do not tilt it). In-plane shifts of the edge, such
    as the staircase of a non-rectangular domain on a grid, drop out to first order.

    Args:
        sample: SurfaceSample.
        side: +1 or -1.

    Returns:
        (x (m,), offset (m,)) in length units, in the canonical frame; the offsets are NaN if
        m <= SMOOTH_DEGREE + 3.

    Raises:
        ValueError: ``side`` not +1 or -1, or an undefined frame (see ``canonical_frame``).
    """
    s = rigid_align(sample)
    xe, _, E, Ey = edge_nodes(s, side)
    xc, C, _, B, N = centreline_frames(s)
    common, ie, ic = np.intersect1d(xe, xc, return_indices=True)
    d, ey, B, N = E[ie] - C[ic], Ey[ie], B[ic], N[ic]
    if common.size <= SMOOTH_DEGREE + 3:
        return common, np.full(common.size, np.nan)
    lam = _smooth(common, np.column_stack([np.sum(ey * B, 1), np.sum(ey * N, 1)]))
    perp = np.column_stack([-lam[:, 1], lam[:, 0]]) / np.linalg.norm(lam, axis=1)[:, None]
    return common, np.sum(d * B, 1) * perp[:, 0] + np.sum(d * N, 1) * perp[:, 1]


def amplitude_spectrum(x, signal, pad=PAD):
    """(freq (1/length), amplitude (length)) of the signal minus its degree-4 trend.

    The signal is resampled to uniform x (linear interpolation), Hann-windowed and
    zero-padded; amplitudes are corrected for the window's coherent gain.

    Args:
        x: (m,) increasing positions (length).
        signal: (m,) values at x (length).
        pad: least zero-padding factor of the FFT.

    Returns:
        (freq, amplitude), one-sided, each an array.
    """
    xu = np.linspace(x[0], x[-1], x.size)
    su = np.interp(xu, x, signal)
    resid = su - _smooth(xu, su)
    w = np.hanning(xu.size)
    nfft = int(2 ** np.ceil(np.log2(pad * xu.size)))
    amp = 2 * np.abs(np.fft.rfft(resid * w, nfft)) / np.sum(w)
    return np.fft.rfftfreq(nfft, xu[1] - xu[0]), amp


def _parabolic_peak(freq, amp, f_min):
    """(frequency, height) of the highest peak above f_min, refined by a parabola."""
    ks = np.flatnonzero((freq >= f_min) & (np.arange(freq.size) < freq.size - 1))
    k = ks[np.argmax(amp[ks])]
    a, b, c = amp[k - 1], amp[k], amp[k + 1]
    den = a - 2 * b + c
    delta = 0.5 * (a - c) / den if den != 0 else 0.0
    return freq[k] + delta * (freq[1] - freq[0]), b - 0.25 * (a - c) * delta


def edge_waviness(sample, side=+1) -> Waviness:
    """Dominant wave of the edge y = side*W/2 (see Waviness for units).

    Signal: ``edge_signal``; trend: degree-4 polynomial in x; spectrum: Hann window,
    zero-padded FFT; peak: the highest one at >= 1 wave per edge length, located by
    parabolic interpolation. Amplitude = the window-corrected peak height (2 |F| / sum w),
    chosen over RMS*sqrt(2) because it isolates the dominant wave from the trend's
    leftovers. The caller must check that the grid has several points per wavelength
    (>= 4) and that n_waves >= 2 before trusting the wavelength (a degree-4 trend absorbs
    part of a wave longer than about half the edge).

    Args:
        sample: SurfaceSample.
        side: +1 or -1.

    Returns:
        The Waviness; no waves (n_waves 0, wavelength inf) when the signal has too few points
        or non-finite values (amplitude NaN), or its peak is below ZERO_AMPLITUDE * W.

    Raises:
        ValueError: ``side`` not +1 or -1, or an undefined frame (see ``canonical_frame``).
    """
    x, sig = edge_signal(sample, side)
    empty = np.array([])
    if x.size <= SMOOTH_DEGREE + 3 or not np.all(np.isfinite(sig)):
        return Waviness(0.0, np.inf, np.nan, empty, empty)
    length = x[-1] - x[0]
    freq, amp = amplitude_spectrum(x, sig)
    f, height = _parabolic_peak(freq, amp, 1 / length)
    if height <= ZERO_AMPLITUDE * sample.W or f <= 0:
        return Waviness(0.0, np.inf, float(height), freq, amp)
    return Waviness(float(length * f), float(1 / f), float(height), freq, amp)
