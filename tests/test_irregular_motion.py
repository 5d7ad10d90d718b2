"""``motion.kind: irregular`` and ``irregular_roll`` (issue 37, part 4): a sway or a roll
from a spectrum and a seed.

The periodogram's spectral moments against the target's, the Rayleigh-amplitude sum's ensemble
mean, reproducibility from the seed, the acceleration as the second derivative of the
displacement (ramp included), the scene keys and a short run; the same for the roll, and the
tabulated spectrum, the wave spectrum times a tabulated RAO and the refused key sets."""

from pathlib import Path

import numpy as np
import pytest
from scipy import signal

import solver
from solver.motion import make_motion, smoothstep
from solver.motion.irregular import jonswap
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


def test_the_compiled_sum_is_the_cosine_sum_at_a_scalar_and_an_array():
    """``SpectralSum`` (one compiled pass over the components) against the three sums of the
    module docstring written out with numpy, ramp included, at scalar times (the solver's one
    per step) and at an array of times; the scalar path gives floats."""
    m = _motion(5, ramp_time=5.0)
    s = m.series
    t = np.linspace(0.0, 30.0, 301)
    arg = np.multiply.outer(t, s.omega) + s.phase
    q = np.cos(arg) @ s.amplitude
    dq = -np.sin(arg) @ (s.amplitude * s.omega)
    ddq = -np.cos(arg) @ (s.amplitude * s.omega**2)
    r, dr, ddr = smoothstep(t / 5.0)
    dr, ddr = dr / 5.0, ddr / 25.0
    expected = (r * q, dr * q + r * dq, ddr * q + 2 * dr * dq + r * ddq)
    scale = [np.abs(e).max() for e in expected]
    for got, want, size in zip(s(t), expected, scale, strict=True):
        assert np.abs(got - want).max() < 1e-13 * size
    for k in (0, 37, 120, 300):
        point = s(float(t[k]))
        assert all(isinstance(v, float) for v in point)
        for got, want, size in zip(point, expected, scale, strict=True):
            assert abs(got - want[k]) < 1e-13 * size


def test_the_scalar_ramp_is_the_array_ramp():
    """``smoothstep`` of a scalar (plain floats) equals the array form to round-off, inside,
    at both ends and clipped outside [0, 1]."""
    s = np.array([-0.5, 0.0, 1e-3, 0.3, 0.5, 0.7, 0.999, 1.0, 1.7])
    arrays = smoothstep(s)
    for k, value in enumerate(s):
        for got, want in zip(smoothstep(float(value)), arrays, strict=True):
            assert isinstance(got, float)
            assert got == pytest.approx(want[k], rel=1e-13, abs=1e-13)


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


# ---- irregular_roll, tabulated spectra and RAOs -----------------------------------------

ROLL = {
    "kind": "irregular_roll",
    "significant_amplitude": 4.0,  # degrees
    "peak_period": 1.9,  # near T_1 = 1.917 s of the SPHERIC 10 fill
    "gamma": 3.3,
    "components": 256,
    "band_low": 0.5,
    "band_high": 3.0,
    "ramp_time": 0.0,
    "pivot_x": 0.45,
}
DEG = np.pi / 180.0


def _roll(seed, **changes):
    return make_motion({**ROLL, "seed": seed, **changes}, 9.81)


def _beats(m, periods=10):
    """Times over ``periods`` beat periods 2 pi / d_omega of ``m``'s bands (DT apart)."""
    return np.arange(0.0, periods * 2.0 * np.pi / m.d_omega, DT)


def _write(path, header, omega, value):
    path.write_text(
        f"omega_rad_s,{header}\n"
        + "".join(f"{w:.17g},{v:.17g}\n" for w, v in zip(omega, value, strict=True))
    )
    return str(path)


def _series(m, t):
    """The motion's own variable: the displacement (m) of a sway, the angle (rad) of a roll."""
    return m.angles(t)[0] if m.kind == "irregular_roll" else m.displacement(t)


def test_roll_periodogram_moments_match_the_target_spectrum():
    """The sway's tolerances: each of 8 seeds within 35 %, their mean within 10 %; and
    4 sqrt(m0) of the target angle is significant_amplitude in radians."""
    t = _beats(_roll(0))
    ratios = []
    for seed in range(8):
        m = _roll(seed)
        m0, _, m2 = _periodogram_moments(m.angles(t)[0])
        ratios.append((m0 / m.spectral_moment(0), m2 / m.spectral_moment(2)))
    ratios = np.array(ratios)
    assert 4.0 * np.sqrt(_roll(0).spectral_moment(0)) == pytest.approx(4.0 * DEG, rel=1e-12)
    assert np.all(np.abs(ratios - 1.0) < 0.35)
    assert ratios.mean(axis=0) == pytest.approx([1.0, 1.0], abs=0.10)


def test_the_roll_is_the_sway_sum_in_radians():
    """One spectral sum: the roll of significant_amplitude A degrees is the sway of A * pi / 180
    metres with the same seed (to round-off), and it does not translate the tank."""
    t = np.linspace(0.0, 30.0, 3001)
    roll = _roll(5, ramp_time=2.0)
    sway = _motion(5, peak_period=1.9, significant_amplitude=4.0 * DEG, ramp_time=2.0)
    theta, _, accel = roll.angles(t)
    assert theta == pytest.approx(sway.displacement(t), rel=1e-12, abs=1e-15)
    assert accel == pytest.approx(sway.acceleration(t), rel=1e-12, abs=1e-13)
    assert np.array_equal(roll.displacement(t), np.zeros_like(t)) and roll.pivot == (0.45, 0.0)


def test_equal_seeds_give_equal_roll():
    t = np.linspace(0.0, 50.0, 2001)
    a, b, c = _roll(3), _roll(3), _roll(4)
    for x, y in zip(a.angles(t), b.angles(t), strict=True):
        assert np.array_equal(x, y)
    assert not np.array_equal(a.angles(t)[0], c.angles(t)[0])


def test_roll_rate_and_acceleration_are_the_derivatives_with_the_ramp():
    m = _roll(2, ramp_time=5.0)
    t = np.linspace(0.0, 10.0, 20001)
    theta, rate, accel = m.angles(t)
    assert theta[0] == 0.0 and rate[0] == 0.0 and accel[0] == pytest.approx(0.0, abs=1e-12)
    first = np.gradient(theta, t)
    # measured: 1.1e-6, 1.5e-6 and 2.9e-6 of the largest rate and acceleration
    assert np.abs(first[5:-5] - rate[5:-5]).max() < 1e-4 * np.abs(rate).max()
    assert np.abs(np.gradient(rate, t)[5:-5] - accel[5:-5]).max() < 1e-4 * np.abs(accel).max()
    second = np.gradient(first, t)
    assert np.abs(second[5:-5] - accel[5:-5]).max() < 1e-4 * np.abs(accel).max()


def _jonswap_table(tmp_path, m, peak_period, unit, normalised=True):
    """The JONSWAP of ``m`` at its band edges and midpoints (so that the component frequencies
    are table nodes), in the scene's unit (m^2 s, deg^2 s): ``m``'s target spectrum, or
    (``normalised=False``) the bare shape."""
    peak = 2.0 * np.pi / peak_period
    half = 0.5 * m.d_omega
    nodes = np.sort(np.concatenate([m.omega - half, m.omega, [m.omega[-1] + half]]))
    scale = m.spectrum / jonswap(m.omega, peak, 3.3) / unit**2
    assert np.ptp(scale) < 1e-12 * scale[0]
    density = jonswap(nodes, peak, 3.3) * (scale[0] if normalised else 1.0)
    return _write(tmp_path / "spectrum.csv", "density", nodes, density)


@pytest.mark.parametrize("kind", ["irregular", "irregular_roll"])
def test_a_tabulated_jonswap_reproduces_the_jonswap_motion(tmp_path, kind):
    """The table's own m0, and the bare shape rescaled by significant_amplitude, both give
    the JONSWAP motion of the same seed to round-off (the bands are recomputed from the
    table's first and last frequency, so the frequencies differ in the last bits)."""
    spec, unit = (SPEC, 1.0) if kind == "irregular" else (ROLL, DEG)
    reference = make_motion({**spec, "seed": 6, "ramp_time": 3.0}, 9.81)
    keep = {k: v for k, v in spec.items() if k not in ("peak_period", "significant_amplitude")}
    t = np.linspace(0.0, 60.0, 6001)
    expected = _series(reference, t)
    rescale = {"significant_amplitude": spec["significant_amplitude"]}
    for normalised, scale in ((True, {}), (False, rescale)):
        path = _jonswap_table(tmp_path, reference, spec["peak_period"], unit, normalised)
        table = make_motion(
            {**keep, "seed": 6, "ramp_time": 3.0, "spectrum_file": path, **scale}, 9.81
        )
        assert table.omega == pytest.approx(reference.omega, rel=1e-14)
        assert table.spectrum == pytest.approx(reference.spectrum, rel=1e-12)
        assert np.abs(_series(table, t) - expected).max() < 1e-12 * np.abs(expected).max()


def _wave(spec, height):
    """The JONSWAP wave elevation spectrum of ``spec``'s bands with 4 sqrt(m0) = height."""
    peak = 2.0 * np.pi / spec["peak_period"]
    edges = peak * np.linspace(spec["band_low"], spec["band_high"], spec["components"] + 1)
    omega, d_omega = 0.5 * (edges[1:] + edges[:-1]), edges[1] - edges[0]
    shape = jonswap(omega, peak, spec["gamma"])
    return omega, d_omega, shape * (height / 4.0) ** 2 / (shape.sum() * d_omega)


def _rao_spec(spec, path, height):
    keep = {k: v for k, v in spec.items() if k != "significant_amplitude"}
    return {**keep, "rao_file": path, "significant_wave_height": height}


@pytest.mark.parametrize(
    ("kind", "rao", "unit"), [("irregular", 2.0, 1.0), ("irregular_roll", 30.0, DEG)]
)
def test_a_constant_rao_gives_the_wave_jonswap_times_its_square(tmp_path, kind, rao, unit):
    """m0 = (c Hs)^2 / 16 on the discrete bands, S = c^2 S_wave, and the motion is the JONSWAP
    motion of significant_amplitude c Hs with the same seed, to round-off."""
    spec = SPEC if kind == "irregular" else ROLL
    height = 0.05
    path = _write(tmp_path / "rao.csv", "rao", np.linspace(0.0, 40.0, 9), np.full(9, rao))
    m = make_motion({**_rao_spec(spec, path, height), "seed": 1, "ramp_time": 2.0}, 9.81)
    omega, _, wave = _wave(spec, height)
    assert np.array_equal(m.omega, omega)
    assert m.spectral_moment(0) == pytest.approx((rao * unit * height) ** 2 / 16.0, rel=1e-12)
    assert m.spectrum == pytest.approx((rao * unit) ** 2 * wave, rel=1e-14)
    same = {**spec, "significant_amplitude": rao * height, "seed": 1, "ramp_time": 2.0}
    same = make_motion(same, 9.81)
    t = np.linspace(0.0, 60.0, 6001)
    expected = _series(same, t)
    assert np.abs(_series(m, t) - expected).max() < 1e-12 * np.abs(expected).max()


def test_the_rao_of_a_band_limited_response(tmp_path):
    """A trapezoid roll RAO (0 below 2.5 and above 5 rad/s, 20 deg/m over 3 to 4 rad/s) on
    the JONSWAP waves: the target is |RAO|^2 S_wave at the components (zero outside the band),
    the periodogram's m0 and m2 match it within the sway's tolerances, and the motion has no
    energy outside the band (a record of 10 beat periods: the components are periodogram
    bins; measured 6e-26 of the total)."""
    omega_rao, rao = [0.0, 2.5, 3.0, 4.0, 5.0, 20.0], [0.0, 0.0, 20.0, 20.0, 0.0, 0.0]
    spec = _rao_spec(ROLL, _write(tmp_path / "rao.csv", "rao", omega_rao, rao), 0.1)
    m = make_motion({**spec, "seed": 0}, 9.81)
    omega, _, wave = _wave(ROLL, 0.1)
    expected = (np.interp(omega, omega_rao, rao) * DEG) ** 2 * wave
    assert m.spectrum == pytest.approx(expected, rel=1e-12, abs=0.0)
    outside = (m.omega <= 2.5) | (m.omega >= 5.0)
    assert np.all(m.spectrum[outside] == 0.0) and np.sum(~outside) > 70
    t = _beats(m)
    ratios = []
    for seed in range(8):
        m = make_motion({**spec, "seed": seed}, 9.81)
        theta = m.angles(t)[0]
        m0, _, m2 = _periodogram_moments(theta)
        ratios.append((m0 / m.spectral_moment(0), m2 / m.spectral_moment(2)))
        f, pxx = signal.periodogram(theta, fs=1.0 / DT, detrend=False)
        band = (2.0 * np.pi * f > 2.5) & (2.0 * np.pi * f < 5.0)
        assert pxx[~band].sum() < 1e-6 * pxx.sum()
    ratios = np.array(ratios)
    assert np.all(np.abs(ratios - 1.0) < 0.35)
    assert ratios.mean(axis=0) == pytest.approx([1.0, 1.0], abs=0.10)


BAD = [
    # (the scene's motion keys, the key named, words of the rule)
    ({"rao_file": "rao.csv", "peak_period": 1.9}, "motion.rao_file", "significant_wave_height"),
    ({"rao_file": "rao.csv", "significant_wave_height": 0.1}, "motion.rao_file", "peak_period"),
    (
        {
            "rao_file": "rao.csv",
            "significant_wave_height": 0.1,
            "peak_period": 1.9,
            "significant_amplitude": 4.0,
        },
        "motion.significant_amplitude",
        "left out with rao_file",
    ),
    ({"rao_file": "rao.csv", "spectrum_file": "s.csv"}, "motion.rao_file", "not both"),
    ({"spectrum_file": "s.csv", "peak_period": 1.9}, "motion.peak_period", "left out with spec"),
    (
        {"significant_amplitude": 4.0, "peak_period": 1.9, "significant_wave_height": 0.1},
        "motion.significant_wave_height",
        "left out without rao_file",
    ),
    ({"peak_period": 1.9}, "missing required key 'significant_amplitude'", ""),
]


@pytest.mark.parametrize(("keys", "named", "rule"), BAD)
@pytest.mark.parametrize("kind", ["irregular", "irregular_roll"])
def test_inconsistent_keys_are_refused_in_one_line(kind, keys, named, rule):
    """By the scene loader (the schema) and by make_motion (the same rules), with one line
    that names the key, its value and what is allowed."""
    motion = {"kind": kind, **keys, **({"pivot_x": 0.45} if kind == "irregular_roll" else {})}
    for make in (
        lambda: load_scene("spheric10_lateral_water", [f"motion={motion}"]),
        lambda: make_motion(motion, 9.81),
    ):
        with pytest.raises(ConfigError) as error:
            make()
        message = str(error.value)
        assert "\n" not in message and named in message and rule in message
        if named.startswith("motion."):
            value = keys[named.removeprefix("motion.")]
            assert f"{named} = {value!r} is not allowed: must be" in message


def test_a_missing_or_bad_table_is_one_line(tmp_path):
    missing = str(tmp_path / "nope.csv")
    roll = f"motion={{kind: irregular_roll, pivot_x: 0.45, spectrum_file: {missing}}}"
    line = (
        f"scene: motion.spectrum_file = {missing!r} is not allowed: no such file (a relative "
        "path is found next to the scene file, an override's in the working directory)"
    )
    # the loader reads the table: the scene is refused when it loads
    with pytest.raises(ConfigError) as error:
        load_scene(
            "spheric10_lateral_water",
            [roll, "resolution.l0=0.02", "time.end=0.1", "snapshots=[]", "outputs={}"],
        )
    assert str(error.value) == line
    scene = load_scene(
        "spheric10_lateral_water",
        ["motion={kind: irregular_roll, pivot_x: 0.45, significant_amplitude: 4.0, "
         "peak_period: 1.9}", "resolution.l0=0.02", "time.end=0.1", "snapshots=[]",
         "outputs={}"],
    )  # fmt: skip
    with pytest.raises(ConfigError) as error:
        make_motion({**scene["motion"], "spectrum_file": missing, "peak_period": None}, 9.81)
    assert str(error.value) == line
    scene["motion"]["peak_period"] = None  # a table is the spectrum: no peak period
    bad = _write(tmp_path / "bad.csv", "rao", np.arange(8.0), np.ones(8))
    with pytest.raises(ConfigError, match="motion.spectrum_file") as error:
        make_motion({**scene["motion"], "spectrum_file": bad}, 9.81)
    assert "omega_rad_s,density" in str(error.value) and "\n" not in str(error.value)
    negative = _write(tmp_path / "neg.csv", "density", np.arange(8.0), -np.ones(8))
    with pytest.raises(ConfigError, match="needs density >= 0"):
        make_motion({**scene["motion"], "spectrum_file": negative}, 9.81)
    sway = {"kind": "irregular", "peak_period": 1.3, "significant_wave_height": 0.1}
    with pytest.raises(ConfigError, match="motion.rao_file = .* no such file"):
        make_motion({**sway, "rao_file": missing}, 9.81)


def test_the_roll_scene_keys_and_a_short_spheric10_run():
    roll = (
        "motion={kind: irregular_roll, significant_amplitude: 4.0, peak_period: 1.9, "
        "pivot_x: 0.45, seed: 2, ramp_time: 0.5}"
    )
    scene = load_scene(
        "spheric10_lateral_water",
        [
            roll,
            "resolution.l0=0.02",
            "time.end=0.3",
            "time.output_interval=0.05",
            "snapshots=[]",
            "outputs={}",
        ],
    )
    assert scene["motion"]["gamma"] == 3.3 and scene["motion"]["pivot_y"] == 0.0
    with pytest.raises(ConfigError, match="motion.amplitude_deg"):
        load_scene("spheric10_lateral_water", [roll[:-1] + ", amplitude_deg: 4}"])
    run = solver.run(scene)
    assert run.attrs["status"] == "completed"
    theta, rate, accel = _roll(2, peak_period=1.9, ramp_time=0.5).angles(run.time.values)
    assert np.abs(theta).max() > 1e-3  # the tank did turn (rad)
    assert run.tank_angle.values == pytest.approx(theta, rel=1e-9, abs=1e-15)
    assert run.tank_angular_velocity.values == pytest.approx(rate, rel=1e-9, abs=1e-15)
    assert run.tank_angular_acceleration.values == pytest.approx(accel, rel=1e-9, abs=1e-15)


def test_a_relative_table_is_found_next_to_the_scene_file(tmp_path):
    """``spectrum_file: spectrum.csv`` in a scene file is the file beside it, wherever the
    command runs (solver.scene.MOTION_FILES)."""
    import yaml

    folder = tmp_path / "case"
    folder.mkdir()
    omega = np.linspace(2.0, 10.0, 40)
    _write(folder / "spectrum.csv", "density", omega, np.exp(-((omega - 5.0) ** 2)))
    scene = yaml.safe_load(
        (Path(__file__).resolve().parents[1] / "data/scenes/sloshing_T1.3.yaml").read_text()
    )
    scene["motion"] = {"kind": "irregular", "spectrum_file": "spectrum.csv", "seed": 3}
    (folder / "scene.yaml").write_text(yaml.safe_dump(scene))
    loaded = load_scene(str(folder / "scene.yaml"))
    assert loaded["motion"]["spectrum_file"] == str((folder / "spectrum.csv").resolve())
