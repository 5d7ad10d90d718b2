"""``motion.kind: irregular`` and ``irregular_roll``: a sway or a roll of the tank drawn from a
spectrum and a seed (issue 37, part 4).

The motion q(t) is the tank displacement x (m) for ``irregular`` and the roll angle theta about
the axis ``(pivot_x, pivot_y)`` for ``irregular_roll`` (degrees in the scene, radians inside;
sign, frame and body force as :mod:`solver.motion.roll`).  It is a sum of ``components``
cosines (:class:`SpectralSum`, shared by both kinds),

    q(t) = r(t) Q(t),   Q(t) = sum_i a_i cos(w_i t + phi_i),

at the midpoints ``w_i`` of equal bands ``dw``, with phases ``phi_i`` uniform in [0, 2 pi) and
Rayleigh amplitudes ``a_i = sqrt(2 S(w_i) dw) R_i``, ``R_i = sqrt(-ln U_i)`` (so
``E[R_i^2] = 1`` and ``E[a_i^2 / 2] = S(w_i) dw``), both from
``numpy.random.default_rng(seed)``: the random-amplitude scheme, whose sum is Gaussian for any
number of components (Tucker, Challenor & Carter 1984, Appl. Ocean Res. 6, 118-122), so members
of different seeds are independent realizations of one sea state, and equal seeds give equal
motion bit for bit.  The ramp ``r(t)`` is the quintic smoothstep of ``t / ramp_time``
(:func:`solver.motion.base.smoothstep`; r = r' = r'' = 0 at t = 0: the tank starts from rest),
and the derivatives are exact:

    q' = r' Q + r Q',   q'' = r'' Q + 2 r' Q' + r Q'',
    Q' = -sum_i a_i w_i sin(w_i t + phi_i),   Q'' = -sum_i a_i w_i^2 cos(w_i t + phi_i).

``S`` is the one-sided spectrum of the motion (m0 = sum_i S(w_i) dw its variance; m^2 s, and
deg^2 s in a roll's table), from one of three sources (:func:`motion_spectrum`):

1. JONSWAP (the default: ``significant_amplitude``, ``peak_period``, ``gamma``), the shape of
   Hasselmann et al. 1973 (Dtsch. Hydrogr. Z. A8(12)),

       J(w) = w^-5 exp(-5/4 (w_p / w)^4) gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)),

   ``sigma`` 0.07 below ``w_p = 2 pi / peak_period``, 0.09 above, on the bands over
   [``band_low``, ``band_high``] times ``w_p``, and ``S = C J`` with ``C`` set so that the
   discrete spectrum has the significant double amplitude ``4 sqrt(m0) = significant_amplitude``:
   ``C = (significant_amplitude / 4)^2 / (sum_i J(w_i) dw)``.
2. ``spectrum_file``: a table ``omega_rad_s, density`` of S.  The bands span the table's first
   to last frequency (``band_low``, ``band_high``, ``gamma`` are not read, ``peak_period`` is
   refused); S(w_i) is the linear interpolation of the table (0 outside it).  With
   ``significant_amplitude`` the spectrum is rescaled to ``4 sqrt(m0) = significant_amplitude``
   on the bands, without it the table's own m0 stays.
3. ``rao_file``: a table ``omega_rad_s, rao`` of the response amplitude operator |H| (motion
   amplitude per wave amplitude: m/m for the sway, deg/m for the roll), linearly interpolated
   (0 outside the table).  The JONSWAP of 1. is then the wave elevation's, ``S_eta = C J`` on
   the same bands with ``4 sqrt(m0_eta) = significant_wave_height`` (Hs, the standard
   definition), and the motion's is the response spectrum of a linear system,

       S(w) = |H(w)|^2 S_eta(w)

   (St. Denis & Pierson 1953, Trans. SNAME 61, 280-357; Newman 1977, Marine Hydrodynamics,
   MIT Press, ch. 6), not rescaled: ``significant_amplitude`` is refused.  The phase of H would
   only shift the random phases: only |H| is read.

The keys that go together are the kinds' :attr:`~solver.motion.base.Motion.rules`
(:data:`RULES`): an inconsistent set is refused with one line naming the key.  A table is read
by :func:`solver.motion.table.read_table` (header, at least 6 rows, increasing frequencies,
finite values); in a scene file a relative path is found next to the scene file
(:data:`solver.scene.MOTION_FILES`), given as an override or a mapping it is taken from the
working directory; the loader reads the tables, so a bad one is refused when the scene loads.
The roll's :attr:`spectrum`, :meth:`spectral_moment` and angles are in radians.
"""

import os

import numba
import numpy as np

from solver.motion.base import WHAT, Motion, Rule, smoothstep
from solver.motion.roll import _PIVOT, Rotation
from solver.motion.table import read_table
from solver.schema import ConfigError, integer, number


def jonswap(omega, peak_omega, gamma):
    """The JONSWAP shape at angular frequencies ``omega`` (unnormalised; see the module)."""
    omega = np.asarray(omega, dtype=float)
    sigma = np.where(omega <= peak_omega, 0.07, 0.09)
    peak = gamma ** np.exp(-((omega - peak_omega) ** 2) / (2.0 * sigma**2 * peak_omega**2))
    return omega**-5.0 * np.exp(-1.25 * (peak_omega / omega) ** 4) * peak


def _scaled(shape, d_omega, significant):
    """``shape`` times the constant that gives the bands ``4 sqrt(m0) = significant``."""
    m0 = (significant / 4.0) ** 2
    return shape * m0 / (shape.sum() * d_omega)


def _bands(edges):
    """Midpoints and width of the equal bands between ``edges``."""
    return 0.5 * (edges[1:] + edges[:-1]), edges[1] - edges[0]


def _table(key, path, value):
    """``(omega, value)`` of the CSV ``path`` of ``motion.<key>`` with the header
    ``omega_rad_s,<value>``; a missing or bad file is a one-line :class:`ConfigError`."""
    where = f"motion.{key}"
    if not os.path.isfile(path):
        raise ConfigError.at(
            WHAT,
            where,
            path,
            "no such file (a relative path is found next to the scene file, an override's in the "
            "working directory)",
        )
    try:
        omega, y = read_table(path, columns=("omega_rad_s", value))
    except (OSError, ValueError) as exc:
        reason = str(exc).removeprefix(f"{path}: ").splitlines()[0]
        raise ConfigError.at(WHAT, where, path, reason) from None
    if not (np.all(np.isfinite(omega)) and omega[0] >= 0.0):
        raise ConfigError.at(WHAT, where, path, "needs finite omega_rad_s >= 0")
    if value == "density" and np.any(y < 0.0):
        raise ConfigError.at(WHAT, where, path, "needs density >= 0 (a one-sided spectrum)")
    return omega, y


def motion_spectrum(
    unit,
    significant_amplitude,
    peak_period,
    gamma,
    components,
    band_low,
    band_high,
    significant_wave_height,
    spectrum_file,
    rao_file,
):
    """``(omega, d_omega, S)``: the component frequencies, the band width and the one-sided
    motion spectrum at them, from the parameters of an irregular kind (module docstring; None:
    not given).  ``unit`` turns the scene's motion unit into the one inside (1 for metres,
    pi / 180 for degrees: an amplitude or RAO times ``unit``, a density times ``unit^2``)."""
    n = int(components)
    if spectrum_file is not None:
        table_omega, density = _table("spectrum_file", spectrum_file, "density")
        omega, d_omega = _bands(np.linspace(table_omega[0], table_omega[-1], n + 1))
        spectrum = np.interp(omega, table_omega, density, left=0.0, right=0.0) * unit**2
        if not spectrum.sum() > 0.0:
            raise ConfigError.at(
                WHAT, "motion.spectrum_file", spectrum_file, "needs a density > 0 somewhere"
            )
        if significant_amplitude is not None:
            spectrum = _scaled(spectrum, d_omega, float(significant_amplitude) * unit)
        return omega, d_omega, spectrum
    peak = 2.0 * np.pi / float(peak_period)
    omega, d_omega = _bands(peak * np.linspace(float(band_low), float(band_high), n + 1))
    shape = jonswap(omega, peak, float(gamma))
    if rao_file is None:
        return omega, d_omega, _scaled(shape, d_omega, float(significant_amplitude) * unit)
    wave = _scaled(shape, d_omega, float(significant_wave_height))
    table_omega, rao = _table("rao_file", rao_file, "rao")
    rao = np.interp(omega, table_omega, rao * unit, left=0.0, right=0.0)
    return omega, d_omega, rao**2 * wave


@numba.njit(cache=True)
def _spectral_terms(t, omega, phase, amplitude):
    """``Q, Q', Q''`` of the module docstring at each time of ``t``: ``Q = sum_i a_i cos(w_i t +
    phi_i)``, ``Q' = -sum_i a_i w_i sin(...)``, ``Q'' = -sum_i a_i w_i^2 cos(...)``, the three
    sums from one pass over the components (one cosine and one sine each)."""
    q = np.zeros(t.shape[0])
    dq = np.zeros(t.shape[0])
    ddq = np.zeros(t.shape[0])
    for k in range(t.shape[0]):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for i in range(omega.shape[0]):
            arg = t[k] * omega[i] + phase[i]
            c = amplitude[i] * np.cos(arg)
            s0 += c
            s1 -= amplitude[i] * omega[i] * np.sin(arg)
            s2 -= omega[i] * omega[i] * c
        q[k] = s0
        dq[k] = s1
        ddq[k] = s2
    return q, dq, ddq


class SpectralSum:
    """The random-amplitude sum ``q = r(t) sum_i a_i cos(w_i t + phi_i)`` of a one-sided
    spectrum ``spectrum`` at ``omega`` (bands ``d_omega`` wide), phases and amplitudes drawn
    from ``seed``, ramped in over ``ramp_time`` (module docstring)."""

    def __init__(self, omega, d_omega, spectrum, seed, ramp_time):
        self.omega, self.d_omega, self.spectrum = omega, d_omega, spectrum
        rng = np.random.default_rng(int(seed))
        self.phase = rng.uniform(0.0, 2.0 * np.pi, omega.size)
        rayleigh = np.sqrt(-np.log(1.0 - rng.uniform(0.0, 1.0, omega.size)))
        self.amplitude = np.sqrt(2.0 * spectrum * d_omega) * rayleigh
        self.ramp_time = float(ramp_time)

    def moment(self, k):
        """``m_k = sum_i w_i^k S(w_i) dw`` of the target spectrum."""
        return float(np.sum(self.omega**k * self.spectrum) * self.d_omega)

    def __call__(self, t):
        """``(q, q', q'')`` at the times ``t`` (a scalar or an array)."""
        t = np.asarray(t, dtype=float)
        q, dq, ddq = _spectral_terms(t.ravel(), self.omega, self.phase, self.amplitude)
        if t.ndim == 0:
            q, dq, ddq = q[0], dq[0], ddq[0]
        else:
            q, dq, ddq = q.reshape(t.shape), dq.reshape(t.shape), ddq.reshape(t.shape)
        if self.ramp_time > 0.0:
            r, dr, ddr = smoothstep(t / self.ramp_time)
            dr, ddr = dr / self.ramp_time, ddr / self.ramp_time**2
            return r * q, dr * q + r * dq, ddr * q + 2.0 * dr * dq + r * ddq
        return q, dq, ddq


#: the parameters of both irregular kinds (the units: m for ``irregular``, degrees for
#: ``irregular_roll``)
PARAMETERS = {
    "significant_amplitude": number(
        "Significant double amplitude 4 sqrt(m0) of the motion (m; irregular_roll: degrees); "
        "with spectrum_file it rescales the table; not with rao_file.",
        exclusiveMinimum=0,
    ),
    "peak_period": number(
        "Peak period Tp of the JONSWAP spectrum (s): the motion's, or the waves' with rao_file.",
        exclusiveMinimum=0,
    ),
    "gamma": number(
        "JONSWAP peak enhancement (Hasselmann et al. 1973: 3.3).", minimum=1, default=3.3
    ),
    "components": integer("Number of cosine components.", minimum=8, default=256),
    "band_low": number(
        "Lowest frequency of the components, in peak frequencies (not read with "
        "spectrum_file: its frequencies are the band).",
        exclusiveMinimum=0,
        exclusiveMaximum=1,
        default=0.5,
    ),
    "band_high": number(
        "Highest frequency of the components, in peak frequencies (not read with spectrum_file).",
        exclusiveMinimum=1,
        default=3.0,
    ),
    "seed": integer("Seed of the phases and amplitudes.", minimum=0, default=0),
    "ramp_time": number(
        "Time over which the amplitude ramps up (s); quintic smoothstep.",
        minimum=0,
        default=5.0,
    ),
    "significant_wave_height": number(
        "With rao_file: Hs = 4 sqrt(m0) of the wave elevation of the JONSWAP wave spectrum (m).",
        exclusiveMinimum=0,
    ),
    "spectrum_file": {
        "type": "string",
        "minLength": 1,
        "description": "CSV with header omega_rad_s,density: the motion's one-sided spectrum "
        "(rad/s, m^2 s; irregular_roll: deg^2 s); a relative path is found next to the scene "
        "file (an override's: in the working directory).",
    },
    "rao_file": {
        "type": "string",
        "minLength": 1,
        "description": "CSV with header omega_rad_s,rao: the RAO, motion amplitude per wave "
        "amplitude (rad/s, m/m; irregular_roll: deg/m), on the JONSWAP wave spectrum of "
        "significant_wave_height and peak_period; a relative path is found next to the scene "
        "file (an override's: in the working directory).",
    },
}

#: the keys that go together (:class:`solver.motion.base.Rule`, checked in this order)
RULES = (
    Rule(
        key="rao_file",
        given=("spectrum_file",),
        allowed="left out with spectrum_file: the motion spectrum is that table or |RAO|^2 "
        "times the JONSWAP wave spectrum (rao_file), not both",
    ),
    Rule(
        key="significant_amplitude",
        given=("rao_file",),
        allowed="left out with rao_file: the motion spectrum |RAO|^2 S_wave has the scale "
        "that the RAO and significant_wave_height give it",
    ),
    Rule(
        key="rao_file",
        unset=("significant_wave_height",),
        allowed="given with significant_wave_height: Hs = 4 sqrt(m0) of the wave elevation (m) "
        "whose JONSWAP spectrum the RAO turns into motion",
    ),
    Rule(
        key="rao_file",
        unset=("peak_period",),
        allowed="given with peak_period: the peak period of the JONSWAP wave spectrum (s)",
    ),
    Rule(
        key="significant_wave_height",
        unset=("rao_file",),
        allowed="left out without rao_file: it is the height of the waves that an RAO turns "
        "into motion (the motion's own scale is significant_amplitude)",
    ),
    Rule(
        key="peak_period",
        given=("spectrum_file",),
        allowed="left out with spectrum_file: the table is the spectrum (gamma, band_low and "
        "band_high are not read with it either)",
    ),
    Rule(require=("significant_amplitude", "peak_period"), unset=("spectrum_file", "rao_file")),
)


class _Irregular:
    """What the irregular kinds share: the spectral sum :attr:`series` and its spectrum."""

    rules = RULES
    series: SpectralSum

    def _draw(self, unit, seed, ramp_time, **spectrum):
        self.series = SpectralSum(*motion_spectrum(unit, **spectrum), seed, ramp_time)

    @property
    def omega(self):
        """Component frequencies (rad/s)."""
        return self.series.omega

    @property
    def d_omega(self):
        """Band width (rad/s)."""
        return self.series.d_omega

    @property
    def spectrum(self):
        """The target one-sided spectrum at :attr:`omega` (m^2 s; a roll: rad^2 s)."""
        return self.series.spectrum

    @property
    def amplitude(self):
        return self.series.amplitude

    @property
    def phase(self):
        return self.series.phase

    @property
    def ramp_time(self):
        return self.series.ramp_time

    def spectral_moment(self, k):
        """``m_k = sum_i w_i^k S(w_i) dw`` of the target spectrum (m^2 s^-k; a roll: rad^2
        s^-k)."""
        return self.series.moment(k)


class IrregularSway(_Irregular, Motion):
    """Irregular horizontal sway of the tank from a spectrum and a seed (module docstring)."""

    kind = "irregular"
    parameters = PARAMETERS

    def __init__(self, gravity, seed, ramp_time, **spectrum):
        super().__init__(gravity)
        self._draw(1.0, seed, ramp_time, **spectrum)

    def displacement(self, t):
        return self.series(t)[0]

    def acceleration(self, t):
        return self.series(t)[2]


class IrregularRoll(_Irregular, Rotation):
    """Irregular roll of the tank about a fixed axis from a spectrum and a seed (module
    docstring); the scene's amplitudes and tables in degrees."""

    kind = "irregular_roll"
    parameters = {**PARAMETERS, **_PIVOT}
    required = ("pivot_x",)

    def __init__(self, gravity, pivot_x, pivot_y, seed, ramp_time, **spectrum):
        super().__init__(gravity, pivot_x, pivot_y)
        self._draw(np.pi / 180.0, seed, ramp_time, **spectrum)

    def angles(self, t):
        return self.series(t)
