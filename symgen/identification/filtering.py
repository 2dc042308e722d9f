"""From logged positions to q, q̇, q̈ fit for the regressor: zero-phase low-pass and differentiation.

Part of the identification stage.  The cut-off comes from the data's band: f_band is the frequency
below which `BAND_SHARE` of the power of q − mean(q) lies (the highest over the joints; encoder
quantisation is white and a tiny share of it), and the cut-off f_c = `CUTOFF_FACTOR` · f_band, at most
a quarter of the Nyquist frequency.  A 4th-order Butterworth run forward and backward (scipy.signal's
`sosfiltfilt`: zero phase, so the filtered q, q̇, q̈ and τ stay aligned) filters q (and q̇, q̈, τ where
given); q̇ and q̈ missing from the log are central differences of the filtered signal.  Then the
regressor is evaluated at every sample and each of its columns is filtered with the same filter as
the torque (parallel filtering, Gautier 1997): a Coulomb column sgn(q̇) steps where q̇ changes sign, and
the filtered τ sees that step filtered, so the column must be too.  Then every r-th sample is kept (the
rate stays ≥ 20 f_c), and the first and last 1/f_c seconds (the filter's edge transients) are dropped.
At f = f_c / 4 the filter's gain is 1 − 2·10⁻⁵.

May import: the modules of its own package (log).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .log import Log

BAND_SHARE = 0.999
CUTOFF_FACTOR = 4.0
ORDER = 4
RATE_PER_CUTOFF = 20.0


@dataclass
class Filtered:
    """The log's states at its full rate (filtered), the filtered torque, and which samples to keep."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    cutoff: float  # Hz
    band: float  # Hz
    decimation: int
    sos: np.ndarray  # the filter (second-order sections)
    keep: slice  # the samples the estimate uses: edges dropped, every `decimation`-th

    @property
    def kept(self) -> int:
        return len(range(*self.keep.indices(len(self.t))))

    def parallel(self, Y: np.ndarray) -> np.ndarray:
        """The regressor (K, n, p) at every sample, filtered column by column and kept like τ."""
        from scipy.signal import sosfiltfilt

        kept = Y[self.keep].copy()
        for j in range(Y.shape[2]):  # one column at a time: filtfilt's temporaries stay (K, n)
            kept[:, :, j] = sosfiltfilt(self.sos, Y[:, :, j], axis=0)[self.keep]
        return kept


def signal_band(q: np.ndarray, dt: float, share: float = BAND_SHARE) -> float:
    """The frequency (Hz) below which ``share`` of the power of each column of q lies; the largest."""
    centred = q - q.mean(axis=0)
    power = np.abs(np.fft.rfft(centred, axis=0)) ** 2
    frequencies = np.fft.rfftfreq(len(q), dt)
    bands = []
    for column in power.T:
        total = column[1:].sum()
        if total <= 0:
            continue
        cumulative = np.cumsum(column[1:]) / total
        bands.append(frequencies[1:][np.searchsorted(cumulative, share)])
    return float(max(bands)) if bands else float(frequencies[1] if len(frequencies) > 1 else 1.0)


def condition_log(log: Log) -> Filtered:
    """q, q̇, q̈, τ filtered (and differentiated where the log has no q̇, q̈), decimated, edges dropped."""
    from scipy.signal import butter, sosfiltfilt

    dt = log.dt
    nyquist = 0.5 / dt
    band = signal_band(log.q, dt)
    cutoff = min(CUTOFF_FACTOR * band, 0.25 * nyquist)
    sos = butter(ORDER, cutoff, fs=1 / dt, output="sos")

    def smooth(x: np.ndarray) -> np.ndarray:
        return sosfiltfilt(sos, x, axis=0)

    q = smooth(log.q)
    qd = smooth(log.qd) if log.qd is not None else np.gradient(q, dt, axis=0)
    qdd = smooth(log.qdd) if log.qdd is not None else np.gradient(smooth(qd) if log.qd is not None else qd, dt,
                                                                   axis=0)
    tau = smooth(log.tau)
    step = max(1, int(1 / (RATE_PER_CUTOFF * cutoff * dt)))
    edge = int(np.ceil(1 / (cutoff * dt)))
    return Filtered(log.t, q, qd, qdd, tau, cutoff, band, step, sos, slice(edge, max(len(log.t) - edge, edge), step))
