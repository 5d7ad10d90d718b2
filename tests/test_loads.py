"""Load distributions (solver.analysis.loads): fits of seeded synthetic samples, return levels
against closed forms, the goodness of fit with fitted parameters, and the input checks."""

import math

import numpy as np
import pytest
from scipy import stats

from solver.analysis import loads

N = 300
B = 60  # bootstrap sizes of the fast tier (the intervals are coarse, the tests are not)

TRUE = {
    "normal": (stats.norm(5000.0, 800.0), {"location": 5000.0, "scale": 800.0}),
    "lognormal": (stats.lognorm(0.35, 0.0, 4500.0), {"shape": 0.35, "scale": 4500.0}),
    "gumbel": (stats.gumbel_r(4000.0, 900.0), {"location": 4000.0, "scale": 900.0}),
    "gev": (stats.genextreme(-0.1, 4000.0, 900.0), {"shape": -0.1, "location": 4000.0,
                                                     "scale": 900.0}),
    "weibull3": (stats.weibull_min(1.8, 2000.0, 3000.0), {"shape": 1.8, "location": 2000.0,
                                                         "scale": 3000.0}),
}  # fmt: skip


@pytest.mark.parametrize("family", sorted(TRUE))
def test_fit_recovers_the_parameters_of_a_seeded_sample(family):
    """The MLE property (a log-likelihood at least that of the true parameters), the true 90 %
    quantile within 5 %, and for the two-parameter families the true parameters within their
    bootstrap intervals widened by half their width (a 90 % interval of B = 60 refits is coarse;
    the three-parameter shape and location trade off, so their percentile intervals can miss)."""
    dist, true = TRUE[family]
    x = dist.rvs(size=N, random_state=np.random.default_rng(11))
    result = loads.fit(x, family, seed=1, bootstrap=B, gof_bootstrap=20)
    assert result.n == N and set(result.parameters) == set(true)
    assert result.log_likelihood >= np.sum(dist.logpdf(x)) - 1e-6
    level, (lo, hi) = loads.return_level(result, 0.1)
    assert level == pytest.approx(dist.isf(0.1), rel=0.05)
    assert lo <= level <= hi
    if len(true) == 2:
        for name, value in true.items():
            lo, hi = result.intervals[name]
            width = hi - lo
            assert lo <= result.parameters[name] <= hi
            assert lo - 0.5 * width <= value <= hi + 0.5 * width, (name, value, lo, hi)
    # a sample from the family itself is not rejected
    assert result.ad_p_value > 0.05


def test_gpd_fits_the_exceedances_over_the_threshold():
    threshold = 3000.0
    x = stats.genpareto(0.1, threshold, 600.0).rvs(size=N, random_state=np.random.default_rng(3))
    below = np.full(50, 1000.0)  # below the threshold: left out of the fit
    result = loads.fit(np.concatenate([below, x]), "gpd", threshold=threshold, bootstrap=B,
                       gof_bootstrap=20)  # fmt: skip
    assert result.n == N and result.threshold == threshold
    assert result.parameters["scale"] == pytest.approx(600.0, rel=0.2)
    assert abs(result.parameters["shape"] - 0.1) < 0.15


def test_return_level_against_the_closed_form():
    """Gumbel: x_p = mu - beta ln(-ln(1 - p)); normal: mu + sigma z_(1-p)."""
    x = stats.gumbel_r(4000.0, 900.0).rvs(size=N, random_state=np.random.default_rng(5))
    result = loads.fit(x, "gumbel", bootstrap=B, gof_bootstrap=10)
    mu, beta = result.parameters["location"], result.parameters["scale"]
    for p in (0.1, 0.01, 1e-3):
        level, (lo, hi) = loads.return_level(result, p)
        assert level == pytest.approx(mu - beta * math.log(-math.log(1.0 - p)), rel=1e-12)
        assert lo < level < hi
    y = stats.norm(5000.0, 800.0).rvs(size=N, random_state=np.random.default_rng(6))
    normal = loads.fit(y, "normal", bootstrap=B, gof_bootstrap=10)
    level, _ = loads.return_level(normal, 0.025)
    m, s = normal.parameters["location"], normal.parameters["scale"]
    assert level == pytest.approx(m + s * stats.norm.isf(0.025), rel=1e-12)
    # a rarer level is higher, and its interval wider
    (a, (a0, a1)), (b, (b0, b1)) = loads.return_level(result, 0.1), loads.return_level(result, 1e-3)
    assert b > a and (b1 - b0) > (a1 - a0)


def test_anderson_darling_p_value_rejects_the_wrong_family():
    x = stats.lognorm(0.8, 0.0, 4000.0).rvs(size=N, random_state=np.random.default_rng(9))
    wrong = loads.fit(x, "normal", bootstrap=10, gof_bootstrap=60)
    right = loads.fit(x, "lognormal", bootstrap=10, gof_bootstrap=60)
    assert wrong.ad_p_value < 0.05 < right.ad_p_value
    assert wrong.ad_p_value == pytest.approx(1.0 / 61.0)  # no bootstrap sample as far off


def test_anderson_darling_statistic_against_the_formula_for_a_known_normal():
    x = stats.norm().rvs(size=200, random_state=np.random.default_rng(2))
    ours = loads.anderson_darling(x, stats.norm().cdf)
    z = np.sort(x)
    n = z.size
    i = np.arange(1, n + 1)
    by_hand = -n - np.mean(
        (2 * i - 1) * (np.log(stats.norm.cdf(z)) + np.log(stats.norm.sf(z[::-1])))
    )
    assert ours == pytest.approx(by_hand, rel=1e-10)


def test_a_fit_is_reproducible_from_its_seed():
    x = stats.gumbel_r(4000.0, 900.0).rvs(size=100, random_state=np.random.default_rng(7))
    a = loads.fit(x, "gumbel", seed=4, bootstrap=20, gof_bootstrap=20)
    b = loads.fit(x, "gumbel", seed=4, bootstrap=20, gof_bootstrap=20)
    c = loads.fit(x, "gumbel", seed=5, bootstrap=20, gof_bootstrap=20)
    assert np.array_equal(a.bootstrap, b.bootstrap) and a.ad_p_value == b.ad_p_value
    assert not np.array_equal(a.bootstrap, c.bootstrap)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"family": "frechet"}, "unknown family"),
        ({"family": "normal", "confidence": 1.0}, "confidence"),
        ({"family": "gpd"}, "threshold"),
        ({"family": "normal", "threshold": 1.0}, "gpd family only"),
    ],
)
def test_bad_input_is_refused_in_one_line(kwargs, match):
    with pytest.raises(ValueError, match=match) as error:
        loads.fit(np.arange(10.0), **kwargs)
    assert "\n" not in str(error.value)
    with pytest.raises(ValueError, match="at least 5"):
        loads.fit([1.0, 2.0], "normal")
    with pytest.raises(ValueError, match="not finite"):
        loads.fit([1.0, 2.0, 3.0, 4.0, math.nan], "normal")


# -- the impact table (issue 37, requirement 1) and the command --------------------------------
def _pulse_train(starts, rise=0.010, fall=0.020, peak=5000.0, dt=1e-4, end=3.0):
    """Triangular pulses: 0 -> peak over ``rise``, back to 0 over ``fall``."""
    t = np.arange(0.0, end, dt)
    p = np.zeros_like(t)
    for t0 in starts:
        up = (t >= t0) & (t < t0 + rise)
        down = (t >= t0 + rise) & (t < t0 + rise + fall)
        p = np.maximum(p, np.where(up, peak * (t - t0) / rise, 0.0))
        p = np.maximum(p, np.where(down, peak * (1.0 - (t - t0 - rise) / fall), 0.0))
    return t, p


def test_impact_table_rise_time_duration_and_declustering():
    """Four pulses, two of them 30 ms apart (touching): with a 20 ms declustering gap three
    impacts, without one four.  Rise 10-90 % of a linear 10 ms rise: 8 ms; the impulse between
    the 10 % crossings: 0.99 of the triangle's 75 Pa s."""
    from solver.analysis import impacts

    t, p = _pulse_train((0.5, 1.0, 1.03, 2.0))
    merged = impacts.impact_table(t, p, threshold=500.0, merge_gap=0.02)
    split = impacts.impact_table(t, p, threshold=500.0, merge_gap=0.0)
    assert list(merged.columns) == impacts.IMPACT_TABLE_COLUMNS
    assert len(merged) == 3 and len(split) == 4
    assert merged["rise_time"].to_numpy() == pytest.approx(0.008, abs=2e-4)
    assert split["duration"].to_numpy() == pytest.approx(0.027, abs=2e-4)
    assert merged["duration"].iloc[1] == pytest.approx(0.057, abs=2e-4)
    assert split["impulse"].to_numpy() == pytest.approx(0.99 * 75.0, rel=2e-3)
    assert merged["peak_time"].to_numpy() == pytest.approx([0.51, 1.01, 2.01], abs=2e-4)


def test_the_command_prints_the_impact_table_and_the_fits(tmp_path, capsys):
    import xarray as xr

    starts = 0.3 + 0.2 * np.arange(12)
    t, p = _pulse_train(starts, end=3.0)
    scale = 1.0 + 0.05 * np.random.default_rng(1).standard_normal(t.size)  # peaks that differ
    ds = xr.Dataset(
        {"pressure": (("time", "probe"), (p * scale)[:, None])},
        coords={"time": t, "probe": ["S1"]},
    )
    path = tmp_path / "run.nc"
    ds.to_netcdf(path)
    assert loads.main([str(path), "--probe", "S1", "--threshold", "500", "--merge-gap", "0.02",
                       "--families", "normal", "gumbel", "--bootstrap", "10"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    impacts_part, fits_part = out.split("\n\n")
    assert len(impacts_part.splitlines()) == 1 + 12
    assert fits_part.splitlines()[0].startswith("family,n,parameters,ad_p_value")
    assert [line.split(",")[0] for line in fits_part.splitlines()[1:]] == ["normal", "gumbel"]


# -- simulated against measured (issue 37, requirement 3) ---------------------------------------
def test_compare_samples_sees_a_shift_and_not_its_absence():
    rng = np.random.default_rng(8)
    measured = stats.gumbel_r(4000.0, 900.0).rvs(size=102, random_state=rng)
    same = stats.gumbel_r(4000.0, 900.0).rvs(size=40, random_state=rng)
    doubled = 2.0 * stats.gumbel_r(4000.0, 900.0).rvs(size=40, random_state=rng)
    a = loads.compare_samples(same, measured)
    b = loads.compare_samples(doubled, measured)
    assert a["ks_p_value"] > 0.05 and a["ad_p_value"] > 0.05
    assert a["median_ratio_lo"] < 1.0 < a["median_ratio_hi"]
    assert b["ks_p_value"] < 1e-6 and b["ad_p_value"] <= 0.001
    assert b["median_ratio"] == pytest.approx(2.0, rel=0.15) and b["median_ratio_lo"] > 1.5
    with pytest.raises(ValueError, match="at least 2 simulated"):
        loads.compare_samples([1.0], measured)


def test_detection_power_grows_with_the_members_and_the_shift():
    measured = stats.gumbel_r(4000.0, 900.0).rvs(size=102, random_state=np.random.default_rng(4))
    none = loads.detection_power(measured, 10, 0.0, trials=200)
    assert none < 0.15  # about the test's level (resampled values tie with the measured ones)
    p = [loads.detection_power(measured, m, 0.2, trials=200) for m in (4, 16, 64)]
    assert p[0] < p[1] < p[2] and p[2] > 0.8
    assert loads.detection_power(measured, 16, 0.5, trials=200) > p[1]
    few, many = loads.members_to_detect(measured, 0.2), loads.members_to_detect(measured, 0.1)
    assert few is not None and (many is None or many > few)
    assert loads.detection_power(measured, few, 0.2) >= 0.8
    assert loads.detection_power(measured, few - 1, 0.2) < 0.8


#: the least fraction of seeded samples whose 90 % interval holds the true value.  The
#: percentile bootstrap undercovers a little at these sizes (measured over 100 samples of 200:
#: 0.84-0.92 per parameter, the textbook 0.86 for a normal scale); 0.8 sits below that, and
#: well above the 0.5 of an interval half as wide as it should be.
COVERAGE_FLOOR = 0.8
GPD_THRESHOLD = 3000.0
COVERAGE = {
    **{family: TRUE[family] for family in ("normal", "lognormal", "gumbel", "weibull3")},
    "gpd": (stats.genpareto(0.1, GPD_THRESHOLD, 600.0), {"shape": 0.1, "scale": 600.0}),
}


def _coverage(family, samples, bootstrap, n=200):
    """The fraction of ``samples`` seeded samples of ``n`` values whose interval holds each
    true parameter, and the true 1 % level (``return_level``)."""
    dist, true = COVERAGE[family]
    threshold = GPD_THRESHOLD if family == "gpd" else None
    hits = dict.fromkeys([*true, "return_level"], 0)
    for k in range(samples):
        x = dist.rvs(size=n, random_state=np.random.default_rng(100 + k))
        result = loads.fit(
            x, family, seed=k, threshold=threshold, bootstrap=bootstrap, gof_bootstrap=0
        )
        for name, value in true.items():
            lo, hi = result.intervals[name]
            hits[name] += lo <= value <= hi
        _, (lo, hi) = loads.return_level(result, 0.01)
        hits["return_level"] += lo <= dist.isf(0.01) <= hi
    return {name: count / samples for name, count in hits.items()}


@pytest.mark.parametrize("family", ["normal", "lognormal", "gumbel"])
def test_intervals_hold_the_true_parameters_at_the_stated_rate(family):
    """Over 100 seeded samples of 200 values, the 90 % bootstrap interval (200 refits) of every
    parameter and of the 1 % level holds the true value in at least 80 % of them."""
    rates = _coverage(family, samples=100, bootstrap=200)
    assert min(rates.values()) >= COVERAGE_FLOOR, rates


@pytest.mark.slow
@pytest.mark.parametrize("family", ["weibull3", "gpd"])
def test_intervals_of_the_iterative_families_hold_the_true_values(family):
    """The same for the families whose fits iterate (5-9 ms each), over 60 samples and 100
    refits: every GPD parameter and its 1 % level; of the three-parameter Weibull the shape and
    the 1 % level.  Its location and scale trade off, and their percentile intervals undercover
    (measured: 0.65 and 0.77; docs/loads.md): the likelihood of a Weibull location is not
    regular for a shape below 2 (Smith 1985, Biometrika 72, 67-90)."""
    rates = _coverage(family, samples=60, bootstrap=100)
    if family == "weibull3":
        rates = {name: rates[name] for name in ("shape", "return_level")}
    assert min(rates.values()) >= COVERAGE_FLOOR, rates


@pytest.mark.slow
def test_profile_intervals_of_the_weibull3_hold_the_true_values():
    """Where the bootstrap undercovers, the profile likelihood does not: over the 60 samples
    above, the profile intervals of the three-parameter Weibull hold the true shape, location
    and scale in at least 80 % of them (measured: 0.87, 0.85, 0.82; bootstrap 0.82, 0.65,
    0.77)."""
    dist, true = COVERAGE["weibull3"]
    hits = dict.fromkeys(true, 0)
    for k in range(60):
        x = dist.rvs(size=200, random_state=np.random.default_rng(100 + k))
        result = loads.fit(x, "weibull3", seed=k, bootstrap=100, gof_bootstrap=0)
        for name, value in true.items():
            lo, hi = loads.profile_interval(result, name)
            hits[name] += lo <= value <= hi
    assert min(hits.values()) >= COVERAGE_FLOOR * 60, hits


def test_profile_interval_against_the_closed_form_of_a_normal_sample():
    """Normal mean: the profile log-likelihood is -n/2 ln(s^2 + (xbar - mu)^2) + const, so the
    interval is xbar -+ s sqrt(exp(c / n) - 1), c = chi2_1(0.9); the scale's ends solve
    n ln(sigma / s) + n s^2 / (2 sigma^2) - n / 2 = c / 2 (s the MLE scale)."""
    from scipy import optimize

    x = stats.norm(5000.0, 800.0).rvs(size=N, random_state=np.random.default_rng(8))
    result = loads.fit(x, "normal", bootstrap=B, gof_bootstrap=0)
    n, mean, s = x.size, x.mean(), x.std()
    c = stats.chi2.ppf(0.9, 1)
    half = s * math.sqrt(math.exp(c / n) - 1.0)
    assert loads.profile_interval(result, "location") == pytest.approx(
        (mean - half, mean + half), rel=1e-9
    )

    def gap(sigma):
        return n * math.log(sigma / s) + n * s**2 / (2 * sigma**2) - n / 2 - c / 2

    ends = (optimize.brentq(gap, 0.5 * s, s), optimize.brentq(gap, s, 2.0 * s))
    assert loads.profile_interval(result, "scale") == pytest.approx(ends, rel=1e-6)
    with pytest.raises(ValueError, match="no parameter 'shape'"):
        loads.profile_interval(result, "shape")


def _documented_measured_fits():
    """The measured SPHERIC 10 fit table of docs/loads.md: (impact, family) -> (parameters,
    AD p-value, 1 % level, its interval), as printed there (kPa to 0.1)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "loads.md").read_text()
    rows = {}
    pattern = (
        r"^\| (\d) \| (\w+) \| ([^|]+) \| ([0-9.]+) \| ([0-9.]+) kPa \(([0-9.]+)-([0-9.]+)\) \|$"
    )
    import re

    for m in re.finditer(pattern, text, flags=re.M):
        impact, family, parameters, p, level, lo, hi = m.groups()
        rows[(int(impact), family)] = (parameters.strip(), float(p), *map(float, (level, lo, hi)))
    return rows


def test_the_command_reproduces_the_measured_spheric10_fit_table(capsys):
    """``python -m solver.analysis.loads --measured spheric10`` (seed 0, 200 refits) prints the
    fit table of docs/loads.md: every family of every impact, its parameters to 4 digits, its
    AD p-value to 3 decimals and its 1 % level with the interval to 0.1 kPa."""
    import io

    import pandas as pd

    documented = _documented_measured_fits()
    assert len(documented) == 20
    assert loads.main(["--measured", "spheric10", "--bootstrap", "200"]) == 0
    table = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert len(table) == 20
    for row in table.itertuples(index=False):
        parameters, p, level, lo, hi = documented[(row.impact, row.family)]
        assert row.parameters == parameters
        assert round(row.ad_p_value, 3) == pytest.approx(p, abs=1e-9)
        for value, printed in ((row.return_level, level), (row.return_level_lo, lo),
                               (row.return_level_hi, hi)):  # fmt: skip
            assert round(value / 1000.0, 1) == pytest.approx(printed, abs=1e-9)


@pytest.mark.parametrize("family", ["gev", "weibull3", "gpd"])
def test_compiled_objective_is_scipys_penalised_likelihood(family):
    """The compiled objectives of the generic fits (``_gev_nnlf``, ``_weibull3_nnlf``,
    ``_gpd_nnlf``) equal scipy's ``_penalized_nnlf`` to round-off at random parameters,
    including values outside the support (the penalty), the shape at its special values and
    a scale <= 0 (inf)."""
    rng = np.random.default_rng(5)
    x = stats.genextreme(-0.1, 4000.0, 900.0).rvs(size=120, random_state=rng)
    threshold = float(np.quantile(x, 0.6))
    penalised = 0
    for k in range(3000):
        c = rng.normal(0.0, 0.6) if family != "weibull3" else abs(rng.normal(1.5, 1.0))
        if k % 40 == 0:
            c = {"gev": 0.0, "weibull3": 1.0, "gpd": -1.0}[family]
        scale = rng.normal(900.0, 500.0) if k % 97 else -5.0
        if family == "gpd":
            theta = np.array([c, scale])
            ours = loads._gpd_nnlf(theta, x, threshold)
            theirs = stats.genpareto._penalized_nnlf(np.array([c, threshold, scale]), x)
        else:
            dist, objective = {
                "gev": (stats.genextreme, loads._gev_nnlf),
                "weibull3": (stats.weibull_min, loads._weibull3_nnlf),
            }[family]
            theta = np.array([c, rng.normal(3000.0, 1000.0), scale])
            ours, theirs = objective(theta, x), dist._penalized_nnlf(theta, x)
        if math.isinf(theirs):
            assert ours == theirs
            continue
        penalised += theirs > loads._OUTSIDE_PENALTY
        assert ours == pytest.approx(theirs, rel=1e-12)
    assert penalised > 100  # the penalty branch was exercised


@pytest.mark.parametrize("family", ["gev", "weibull3"])
def test_fit_with_the_compiled_objective_matches_scipys_own(family):
    """The MLE from scipy's Nelder-Mead on the compiled objective is scipy's own fit to the
    optimiser's tolerance (same start, same ``fmin``)."""
    dist, _ = TRUE[family]
    x = dist.rvs(size=150, random_state=np.random.default_rng(3))
    ours = loads._mle(family, x, None)
    if family == "gev":
        loc, scale = stats.gumbel_r.fit(x)
        theirs = np.array(stats.genextreme.fit(x, 0.0, loc=loc, scale=scale))
    else:
        theirs = np.array(stats.weibull_min.fit(x))
    assert ours == pytest.approx(theirs, rel=1e-4, abs=1e-4)
