"""``motion.kind: irregular`` (issue 37, part 4): a JONSWAP sway from a seed.

The periodogram's spectral moments against the target's, the Rayleigh-amplitude sum's ensemble
mean, reproducibility from the seed, the acceleration as the second derivative of the
displacement (ramp included), the scene keys and a short run."""

import numpy as np
import pytest
from scipy import signal

import solver
from solver.motion import make_motion
from solver.scene import load_scene
from solver.schema import ConfigError

SPEC = {
    "kind": "irregular",
    "significant_amplitude": 0.04,
    "peak_period": 1.3,
    "gamma": 3.3,
    "components": 256,
    "band_low": 0.5,
    "band_high": 3.0,
    "ramp_time": 0.0,
}
DT = 0.02
DURATION = 1340.0  # 10 periods of the band spacing 2 pi / d_omega (134 s): the beats average out


def _motion(seed, **changes):
    return make_motion({**SPEC, "seed": seed, **changes}, 9.81)


def _periodogram_moments(x, k_max=2):
    """m_k = int w^k S(w) dw from the one-sided periodogram of x (S per rad/s)."""
    f, pxx = signal.periodogram(x, fs=1.0 / DT, detrend=False)
    omega, s = 2.0 * np.pi * f, pxx / (2.0 * np.pi)
    d = omega[1] - omega[0]
    return [float(np.sum(omega**k * s) * d) for k in range(k_max + 1)]


def test_periodogram_moments_match_the_target_spectrum():
    """Over 8 seeds the periodogram's m0 and m2 average within 10 % of the target's (the
    random-amplitude sum scatters about 10 % per seed with this peaked spectrum: 3 standard
    errors of the mean of 8), each seed within 35 %, and 4 sqrt(m0) is the significant double
    amplitude asked for."""
    t = np.arange(0.0, DURATION, DT)
    ratios = []
    for seed in range(8):
        m = _motion(seed)
        m0, _, m2 = _periodogram_moments(m.displacement(t))
        ratios.append((m0 / m.spectral_moment(0), m2 / m.spectral_moment(2)))
    ratios = np.array(ratios)
    assert 4.0 * np.sqrt(_motion(0).spectral_moment(0)) == pytest.approx(0.04, rel=1e-12)
    assert np.all(np.abs(ratios - 1.0) < 0.35)
    assert ratios.mean(axis=0) == pytest.approx([1.0, 1.0], abs=0.10)


def test_the_target_spectrum_peaks_at_the_peak_period():
    m = _motion(0)
    peak = m.omega[np.argmax(m.spectrum)]
    assert peak == pytest.approx(2.0 * np.pi / 1.3, rel=m.d_omega / peak + 1e-12)


def test_equal_seeds_give_equal_motion():
    t = np.linspace(0.0, 50.0, 2001)
    a, b, c = _motion(3), _motion(3), _motion(4)
    assert np.array_equal(a.displacement(t), b.displacement(t))
    assert np.array_equal(a.acceleration(t), b.acceleration(t))
    assert not np.array_equal(a.displacement(t), c.displacement(t))


def test_acceleration_is_the_second_derivative_with_the_ramp():
    m = _motion(2, ramp_time=5.0)
    t = np.linspace(0.0, 10.0, 20001)
    x, a = m.displacement(t), m.acceleration(t)
    assert x[0] == 0.0 and a[0] == pytest.approx(0.0, abs=1e-12)
    second = np.gradient(np.gradient(x, t), t)
    assert np.abs(second[5:-5] - a[5:-5]).max() < 1e-3 * np.abs(a).max()


def test_the_scene_keys_and_a_short_run():
    irregular = "motion={kind: irregular, significant_amplitude: 0.04, peak_period: 1.3}"
    scene = load_scene("sloshing_T1.3", [irregular])
    assert scene["motion"]["gamma"] == 3.3 and scene["motion"]["seed"] == 0
    with pytest.raises(ConfigError, match="motion.band_low") as error:
        load_scene(
            "sloshing_T1.3",
            ["motion={kind: irregular, significant_amplitude: 0.04, peak_period: 1.3, "
             "band_low: 1.2}"],
        )  # fmt: skip
    assert "\n" not in str(error.value)
    with pytest.raises(ConfigError, match="motion.amplitude"):
        load_scene("sloshing_T1.3", [irregular[:-1] + ", amplitude: 0.06}"])
    run = solver.run(
        load_scene(
            "sloshing_T1.3",
            [
                irregular,
                "resolution.l0=0.015",
                "time.end=0.5",
                "time.output_interval=0.05",
                "snapshots=[]",
                "outputs={}",
            ],
        )  # fmt: skip
    )
    assert run.attrs["status"] == "completed"
    expected = _motion(0, ramp_time=5.0).displacement(run.time.values)
    assert run.tank_displacement.values == pytest.approx(expected, rel=1e-9, abs=1e-15)
