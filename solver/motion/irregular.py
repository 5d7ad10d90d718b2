"""``motion.kind: irregular``: a horizontal sway drawn from a JONSWAP spectrum (issue 37, part 4).

The tank displacement is a sum of ``components`` cosines,

    x(t) = r(t) sum_i a_i cos(w_i t + phi_i),

at the midpoints ``w_i`` of equal bands ``dw`` over ``[w_low, w_high]`` times the peak
frequency ``w_p = 2 pi / peak_period``, with phases ``phi_i`` uniform in [0, 2 pi) and Rayleigh
amplitudes ``a_i = sqrt(2 S(w_i) dw) R_i``, ``R_i = sqrt(-ln U_i)`` (so ``E[R_i^2] = 1`` and
``E[a_i^2 / 2] = S(w_i) dw``), both from ``numpy.random.default_rng(seed)``: the random-
amplitude scheme, whose sum is Gaussian for any number of components (Tucker, Challenor &
Carter 1984, Appl. Ocean Res. 6, 118-122), so members of different seeds are independent
realizations of one sea state, and equal seeds give equal motion bit for bit.

``S`` is the JONSWAP shape (Hasselmann et al. 1973, Dtsch. Hydrogr. Z. A8(12)) of the
displacement,

    S(w) = C w^-5 exp(-5/4 (w_p / w)^4) gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)),

``sigma`` 0.07 below ``w_p``, 0.09 above, with ``C`` set so that the discrete spectrum has the
significant double amplitude ``4 sqrt(m0) = significant_amplitude`` (m0 the variance of x). The
amplitude ramps in over ``ramp_time`` with the quintic smoothstep of
:func:`solver.motion.base.smoothstep`; the acceleration is the exact second derivative of
``r(t) X(t)``.  A wave spectrum times a tabulated RAO is not built (issue 37 leaves it open).
"""

import numpy as np

from solver.motion.base import Motion, smoothstep
from solver.schema import integer, number


def jonswap(omega, peak_omega, gamma):
    """The JONSWAP shape at angular frequencies ``omega`` (unnormalised; see the module)."""
    omega = np.asarray(omega, dtype=float)
    sigma = np.where(omega <= peak_omega, 0.07, 0.09)
    peak = gamma ** np.exp(-((omega - peak_omega) ** 2) / (2.0 * sigma**2 * peak_omega**2))
    return omega**-5.0 * np.exp(-1.25 * (peak_omega / omega) ** 4) * peak


class IrregularSway(Motion):
    """Irregular horizontal sway of the tank from a JONSWAP spectrum and a seed."""

    kind = "irregular"
    parameters = {
        "significant_amplitude": number(
            "Significant double amplitude 4 sqrt(m0) of the tank displacement (m).",
            exclusiveMinimum=0,
        ),
        "peak_period": number("Peak period Tp of the spectrum (s).", exclusiveMinimum=0),
        "gamma": number(
            "JONSWAP peak enhancement (Hasselmann et al. 1973: 3.3).", minimum=1, default=3.3
        ),
        "components": integer("Number of cosine components.", minimum=8, default=256),
        "band_low": number(
            "Lowest frequency of the components, in peak frequencies.",
            exclusiveMinimum=0,
            exclusiveMaximum=1,
            default=0.5,
        ),
        "band_high": number(
            "Highest frequency of the components, in peak frequencies.",
            exclusiveMinimum=1,
            default=3.0,
        ),
        "seed": integer("Seed of the phases and amplitudes.", minimum=0, default=0),
        "ramp_time": number(
            "Time over which the amplitude ramps up (s); quintic smoothstep.",
            minimum=0,
            default=5.0,
        ),
    }
    required = ("significant_amplitude", "peak_period")

    def __init__(
        self,
        gravity,
        significant_amplitude,
        peak_period,
        gamma,
        components,
        band_low,
        band_high,
        seed,
        ramp_time,
    ):
        super().__init__(gravity)
        peak = 2.0 * np.pi / float(peak_period)
        edges = peak * np.linspace(float(band_low), float(band_high), int(components) + 1)
        self.omega = 0.5 * (edges[1:] + edges[:-1])
        d_omega = edges[1] - edges[0]
        shape = jonswap(self.omega, peak, float(gamma))
        # the spectrum with 4 sqrt(m0) = significant_amplitude on the discrete bands
        m0 = (float(significant_amplitude) / 4.0) ** 2
        self.spectrum = shape * m0 / (shape.sum() * d_omega)
        self.d_omega = d_omega
        rng = np.random.default_rng(int(seed))
        self.phase = rng.uniform(0.0, 2.0 * np.pi, self.omega.size)
        rayleigh = np.sqrt(-np.log(1.0 - rng.uniform(0.0, 1.0, self.omega.size)))
        self.amplitude = np.sqrt(2.0 * self.spectrum * d_omega) * rayleigh
        self.ramp_time = float(ramp_time)

    def spectral_moment(self, k):
        """``m_k = sum_i w_i^k S(w_i) dw`` of the target spectrum (m^2 s^-k)."""
        return float(np.sum(self.omega**k * self.spectrum) * self.d_omega)

    def _sway(self, t):
        t = np.asarray(t, dtype=float)
        arg = np.multiply.outer(t, self.omega) + self.phase
        x = np.cos(arg) @ self.amplitude
        v = -np.sin(arg) @ (self.amplitude * self.omega)
        a = -np.cos(arg) @ (self.amplitude * self.omega**2)
        if self.ramp_time > 0.0:
            r, dr, ddr = smoothstep(t / self.ramp_time)
            dr, ddr = dr / self.ramp_time, ddr / self.ramp_time**2
            return r * x, ddr * x + 2.0 * dr * v + r * a
        return x, a

    def displacement(self, t):
        return self._sway(t)[0]

    def acceleration(self, t):
        return self._sway(t)[1]
