"""Distributions of impact loads: maximum-likelihood fits with bootstrap intervals, a goodness of
fit valid with fitted parameters, and return levels (issue 37, part 2).

Sloshing assessment reads a design load from a fitted distribution of many impact peaks, not
from one peak. Pure functions over arrays (no files):

- :func:`fit` fits one family of :data:`FAMILIES` to a sample by maximum likelihood
  (``scipy.stats``; for ``gev``, ``weibull3`` and ``gpd`` scipy's own Nelder-Mead runs on a
  compiled transcription of scipy's objective, :func:`_gev_nnlf` and its kin), with
  confidence intervals of the parameters from a seeded nonparametric bootstrap (the sample
  resampled with replacement and refitted; percentile intervals), and the
  Anderson-Darling statistic with its p-value from a parametric bootstrap (samples drawn from
  the fitted distribution and refitted, so the p-value accounts for the fitted parameters:
  Stephens 1974, J. Am. Stat. Assoc. 69, 730-737; the tabulated critical values of the plain
  test assume known parameters and are too lenient).
- :func:`profile_interval` gives a parameter's profile-likelihood interval (better than the
  bootstrap's for the three-parameter Weibull's location: docs/loads.md);
- :func:`return_level` gives the level exceeded with a given probability and its interval from
  the bootstrap fits; :func:`fit_table` one row per family.
- :func:`compare_samples` sets a simulated ensemble beside measured repetitions (two-sample
  Anderson-Darling and KS, the ratio of medians with its interval); :func:`detection_power`
  and :func:`members_to_detect` say how many members a comparison needs to see a shift.
- ``python -m solver.analysis.loads RUN.nc ... --probe NAME`` (:func:`main`) prints the impact
  table of the runs (:func:`solver.analysis.impacts.impact_table`) and the fits of its peaks.

Families (``scipy.stats`` names and parameterisations):

- ``weibull3``: three-parameter Weibull ``weibull_min(c, loc, scale)``;
- ``gev``: generalised extreme value ``genextreme(c, loc, scale)``; scipy's ``c`` is minus the
  usual shape ``xi`` (``c > 0``: bounded upper tail);
- ``gumbel``: ``gumbel_r(loc, scale)``;
- ``gpd``: generalised Pareto of the exceedances over a ``threshold``,
  ``genpareto(c, loc=threshold, scale)`` with the location fixed at the threshold (peaks over
  threshold: only the sample values above it are fitted);
- ``lognormal``: ``lognorm(s, loc=0, scale)`` (location fixed at 0: a load is positive);
- ``normal``: ``norm(loc, scale)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize, stats

#: family -> (scipy distribution, names of the fitted parameters in scipy's order; ``gpd`` and
#: ``lognormal`` fix the location: at the threshold and at 0)
FAMILIES = {
    "weibull3": (stats.weibull_min, ("shape", "location", "scale")),
    "gev": (stats.genextreme, ("shape", "location", "scale")),
    "gumbel": (stats.gumbel_r, ("location", "scale")),
    "gpd": (stats.genpareto, ("shape", "scale")),
    "lognormal": (stats.lognorm, ("shape", "scale")),
    "normal": (stats.norm, ("location", "scale")),
}


@dataclass(frozen=True)
class Fit:
    """A fitted family: its parameters (scipy's order, :data:`FAMILIES`), their percentile
    intervals at ``confidence``, the bootstrap parameter sets behind them, the sample size, the
    threshold (``gpd``; None otherwise), the maximised log-likelihood and the Anderson-Darling
    statistic with its parametric-bootstrap p-value."""

    family: str
    parameters: dict[str, float]
    intervals: dict[str, tuple[float, float]]
    confidence: float
    n: int
    threshold: float | None
    log_likelihood: float
    ad_statistic: float
    ad_p_value: float
    bootstrap: np.ndarray  # (B, parameters) of the bootstrap refits
    sample: np.ndarray  # the values fitted (above the threshold for gpd)

    def frozen(self, parameters=None):
        """The scipy distribution with these (default: the fitted) parameters."""
        values = list(self.parameters.values()) if parameters is None else list(parameters)
        return _frozen(self.family, np.asarray(values, float), self.threshold)


def _sample(sample: ArrayLike) -> np.ndarray:
    x = np.asarray(sample, dtype=float).ravel()
    if x.size < 5:
        raise ValueError(f"a fit needs at least 5 values, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise ValueError("the sample has values that are not finite")
    return x


#: scipy's penalty per sample value outside the support or with a non-finite log-density
#: (``rv_continuous._nnlf_and_penalty``: ``100 ln(max float)``)
_OUTSIDE_PENALTY = 100.0 * float(np.log(np.finfo(float).max))


@numba.njit(cache=True)
def _weibull3_nnlf(theta, x):
    """``weibull_min``'s penalised negative log-likelihood of ``x`` at ``theta = (c, loc,
    scale)``, as scipy's ``rv_continuous._penalized_nnlf`` forms it: ``inf`` unless ``c > 0``
    and ``scale > 0``; with ``z = (x - loc) / scale``, ``-sum ln f(z) + P n_bad + n ln scale``,
    ``ln f(z) = ln c + (c - 1) ln z - z^c`` (``xlogy``: 0 at ``c = 1, z = 0``) over the values
    in the closed support ``z >= 0`` with a finite ``ln f``, and ``P`` =
    :data:`_OUTSIDE_PENALTY` for each other value.  One compiled loop instead of scipy's
    array calls: the same objective to round-off, 30-60 times faster on 100 values."""
    c, loc, scale = theta[0], theta[1], theta[2]
    if not c > 0.0 or scale <= 0.0:
        return np.inf
    total = 0.0
    bad = 0
    log_c = np.log(c)
    for k in range(x.shape[0]):
        z = (x[k] - loc) / scale
        if not z >= 0.0:
            bad += 1
            continue
        xlogy = 0.0 if (c == 1.0 and z == 0.0) else (c - 1.0) * np.log(z)
        term = log_c + xlogy - z**c
        if np.isfinite(term):
            total += term
        else:
            bad += 1
    return (-total + bad * _OUTSIDE_PENALTY) + x.shape[0] * np.log(scale)


@numba.njit(cache=True)
def _gev_nnlf(theta, x):
    """``genextreme``'s penalised negative log-likelihood at ``theta = (c, loc, scale)``
    (scipy's sign of ``c``), formed as in :func:`_weibull3_nnlf`: ``inf`` unless ``c`` is finite
    and ``scale > 0``; the support of ``z`` is ``z <= 1/c`` for ``c > 0``, ``z >= 1/c`` for
    ``c < 0``, every ``z`` for ``c = 0`` (bounds as scipy's, with its smallest ``|c|`` of the
    smallest normal float); ``ln f(z) = -(1 - c z)^(1/c) + (1/c - 1) ln(1 - c z)``, i.e.
    ``-exp(L) + L - ln(1 - c z)`` with ``L = ln(1 - c z) / c`` (``L = -z`` at ``c = 0``), and
    ``-inf`` where ``c z = 1``, except ``0`` at ``c = z = 1``, as scipy's ``_logpdf``."""
    c, loc, scale = theta[0], theta[1], theta[2]
    if not np.isfinite(c) or scale <= 0.0:
        return np.inf
    tiny = np.finfo(np.float64).tiny
    lower = 1.0 / min(c, -tiny) if c < 0.0 else -np.inf
    upper = 1.0 / max(c, tiny) if c > 0.0 else np.inf
    total = 0.0
    bad = 0
    for k in range(x.shape[0]):
        z = (x[k] - loc) / scale
        if not (lower <= z and z <= upper):
            bad += 1
            continue
        cz = c * z if c != 0.0 else 0.0
        log_ex2 = np.log1p(-cz)
        log_pex2 = np.log1p(-c * z) / c if c != 0.0 else -z
        if cz == 1.0 or cz == -np.inf:
            term = 0.0 if (c == 1.0 and z == 1.0) else -np.inf
        else:
            term = -np.exp(log_pex2) + log_pex2 - log_ex2
        if np.isfinite(term):
            total += term
        else:
            bad += 1
    return (-total + bad * _OUTSIDE_PENALTY) + x.shape[0] * np.log(scale)


@numba.njit(cache=True)
def _gpd_nnlf(theta, x, threshold):
    """``genpareto``'s penalised negative log-likelihood with the location fixed at
    ``threshold``, at ``theta = (c, scale)``, formed as in :func:`_weibull3_nnlf` (scipy's
    ``fit`` with ``floc``): ``inf`` unless ``c`` is finite and ``scale > 0``; the support of
    ``z = (x - threshold) / scale`` is ``[0, -1/c]`` for ``c < 0`` and ``z >= 0`` otherwise;
    ``ln f(z) = -(1 + 1/c) ln(1 + c z)`` (``xlog1py``: 0 at ``c = -1``), ``-z`` at ``c = 0``."""
    c, scale = theta[0], theta[1]
    if not np.isfinite(c) or scale <= 0.0:
        return np.inf
    upper = -1.0 / c if c < 0.0 else np.inf
    total = 0.0
    bad = 0
    for k in range(x.shape[0]):
        z = (x[k] - threshold) / scale
        if not (0.0 <= z and z <= upper):
            bad += 1
            continue
        if c != 0.0:
            xlog1py = 0.0 if c + 1.0 == 0.0 else (c + 1.0) * np.log1p(c * z)
            term = -xlog1py / c
        else:
            term = -z
        if np.isfinite(term):
            total += term
        else:
            bad += 1
    return (-total + bad * _OUTSIDE_PENALTY) + x.shape[0] * np.log(scale)


def _fmin_on(objective, *extra):
    """An ``optimizer`` for ``rv_continuous.fit``: scipy's own Nelder-Mead (``optimize.fmin``,
    its default, same start and tolerances) on a compiled transcription of the family's
    objective instead of scipy's (which costs about 70 us a call in its array machinery)."""

    def optimizer(func, x0, args=(), disp=0):
        return optimize.fmin(objective, x0, args=tuple(args) + extra, disp=disp)

    return optimizer


#: the families whose maximum-likelihood fit is scipy's generic Nelder-Mead, with the compiled
#: objective each gets (:func:`_fmin_on`)
_FAST_OBJECTIVES = {"weibull3": _fmin_on(_weibull3_nnlf), "gev": _fmin_on(_gev_nnlf)}


def _mle(family: str, x: np.ndarray, threshold: float | None) -> np.ndarray:
    """Maximum-likelihood parameters of ``family`` for ``x`` (scipy's order, free ones only)."""
    dist = FAMILIES[family][0]
    if family == "gpd":
        c, _, scale = dist.fit(x, floc=threshold, optimizer=_fmin_on(_gpd_nnlf, float(threshold)))
        return np.array([c, scale])
    if family == "lognormal":
        s, _, scale = dist.fit(x, floc=0.0)
        return np.array([s, scale])
    if family == "gev":
        # from the Gumbel fit (shape 0): scipy's default start lands in a spurious optimum
        # (shape -5 to -7 with a scale of a few Pa on samples of genextreme(-0.1, 4000, 900))
        loc, scale = stats.gumbel_r.fit(x)
        return np.array(dist.fit(x, 0.0, loc=loc, scale=scale, optimizer=_FAST_OBJECTIVES[family]))
    if family in _FAST_OBJECTIVES:
        return np.array(dist.fit(x, optimizer=_FAST_OBJECTIVES[family]))
    return np.array(dist.fit(x))


def _arguments(family: str, p, threshold: float | None) -> tuple:
    """scipy's ``(shape..., loc, scale)`` of ``family`` from its free parameters ``p`` (each may
    be an array: one set per element)."""
    if family == "gpd":
        return (p[0], threshold, p[1])
    if family == "lognormal":
        return (p[0], 0.0, p[1])
    return tuple(p)


def _frozen(family: str, p: np.ndarray, threshold: float | None):
    return FAMILIES[family][0](*_arguments(family, p, threshold))


def anderson_darling(x: np.ndarray, cdf) -> float:
    """``A^2 = -n - (1/n) sum_i (2i - 1) [ln F(x_(i)) + ln(1 - F(x_(n+1-i)))]`` of the sorted
    sample against the CDF ``cdf`` (Anderson & Darling 1954); CDF values are clipped to
    [1e-300, 1 - 1e-16] so that a point outside the support gives a large, finite statistic."""
    x = np.sort(x)
    n = x.size
    f = np.clip(cdf(x), 1e-300, 1.0 - 1e-16)
    i = np.arange(1, n + 1)
    return float(-n - np.sum((2 * i - 1) * (np.log(f) + np.log1p(-f[::-1]))) / n)


def fit(
    sample: ArrayLike,
    family: str,
    confidence: float = 0.9,
    seed: int = 0,
    threshold: float | None = None,
    bootstrap: int = 200,
    gof_bootstrap: int = 200,
) -> Fit:
    """Fit ``family`` (:data:`FAMILIES`) to ``sample`` by maximum likelihood.

    ``gpd`` needs a ``threshold``; only the values above it are fitted. ``bootstrap``
    resamples give the percentile intervals at ``confidence``; ``gof_bootstrap`` samples of the
    fitted distribution give the Anderson-Darling p-value ``(1 + #{A*^2 >= A^2}) / (B + 1)``.
    Both draw from ``numpy.random.default_rng(seed)``, so a fit is reproducible bit for bit.
    Raises ValueError for an unknown family, a bad confidence, fewer than 5 values (above the
    threshold for ``gpd``) or values that are not finite.
    """
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}: one of {', '.join(FAMILIES)}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    x = _sample(sample)
    if family == "gpd":
        if threshold is None or not math.isfinite(threshold):
            raise ValueError("the gpd family needs a finite threshold")
        x = _sample(x[x > threshold])
    elif threshold is not None:
        raise ValueError(f"a threshold applies to the gpd family only, not {family!r}")
    names = FAMILIES[family][1]
    rng = np.random.default_rng(seed)
    p = _mle(family, x, threshold)
    dist = FAMILIES[family][0]
    frozen = _frozen(family, p, threshold)
    log_likelihood = float(np.sum(frozen.logpdf(x)))
    boot = np.array([_mle(family, rng.choice(x, x.size), threshold) for _ in range(bootstrap)])
    alpha = (1.0 - confidence) / 2.0
    intervals = {
        name: (float(np.quantile(boot[:, k], alpha)), float(np.quantile(boot[:, k], 1 - alpha)))
        for k, name in enumerate(names)
    }
    a2 = anderson_darling(x, frozen.cdf)
    exceed = 0
    for _ in range(gof_bootstrap):
        y = frozen.rvs(size=x.size, random_state=rng)
        q = _mle(family, y, threshold)
        # the distribution's cdf, not a frozen one: freezing builds its docstring (0.4 ms)
        arguments = _arguments(family, q, threshold)
        exceed += anderson_darling(y, lambda v, a=arguments: dist.cdf(v, *a)) >= a2
    return Fit(
        family=family,
        parameters={name: float(v) for name, v in zip(names, p, strict=True)},
        intervals=intervals,
        confidence=float(confidence),
        n=int(x.size),
        threshold=None if threshold is None else float(threshold),
        log_likelihood=log_likelihood,
        ad_statistic=a2,
        ad_p_value=(1 + exceed) / (gof_bootstrap + 1),
        bootstrap=boot,
        sample=x,
    )


#: scipy's keyword that fixes each free parameter of a family in a fit (:data:`FAMILIES` order)
_FIXED = {
    "weibull3": ("f0", "floc", "fscale"),
    "gev": ("f0", "floc", "fscale"),
    "gumbel": ("floc", "fscale"),
    "gpd": ("f0", "fscale"),
    "lognormal": ("f0", "fscale"),
    "normal": ("floc", "fscale"),
}


def _profile_log_likelihood(result: Fit, k: int, value: float) -> float:
    """``max over the other parameters of l(theta)`` with parameter ``k`` fixed at ``value``:
    a scipy fit with that parameter fixed, started from the fitted values."""
    dist = FAMILIES[result.family][0]
    p = np.array(list(result.parameters.values()))
    fixed = {_FIXED[result.family][k]: value}
    if result.family == "gpd":
        fixed["floc"] = result.threshold
        start = [p[0]], {"scale": p[1]}
    elif result.family == "lognormal":
        fixed["floc"] = 0.0
        start = [p[0]], {"scale": p[1]}
    elif result.family in ("gumbel", "normal"):
        start = [], {"loc": p[0], "scale": p[1]}
    else:
        start = [p[0]], {"loc": p[1], "scale": p[2]}
    import warnings

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # overflows of a far-off trial value
            q = np.array(dist.fit(result.sample, *start[0], **start[1], **fixed))
    except Exception:  # scipy raises several kinds for an infeasible fixed value
        return -math.inf
    free = [v for j, v in enumerate(q) if not (result.family in ("gpd", "lognormal") and j == 1)]
    with np.errstate(all="ignore"):
        frozen = _frozen(result.family, np.array(free), result.threshold)
        value_ll = float(np.sum(frozen.logpdf(result.sample)))
    return value_ll if math.isfinite(value_ll) else -math.inf


def profile_interval(result: Fit, parameter: str) -> tuple[float, float]:
    """The profile-likelihood interval of one parameter at the fit's confidence: the values
    whose profile log-likelihood lies within ``chi2_1(confidence) / 2`` of the maximum
    (Wilks 1938; Coles 2001, An Introduction to Statistical Modeling of Extreme Values, sec.
    2.6.6), each end found by stepping out from the estimate (steps from the bootstrap
    interval's half-widths, doubling) and bisecting (``scipy.optimize.brentq``).  An end that
    is not reached within 40 doublings is infinite (a likelihood that stays flat)."""
    from scipy import optimize

    names = list(result.parameters)
    if parameter not in names:
        raise ValueError(f"{result.family} has no parameter {parameter!r}: one of {names}")
    k = names.index(parameter)
    estimate = result.parameters[parameter]
    drop = stats.chi2.ppf(result.confidence, 1) / 2.0
    top = _profile_log_likelihood(result, k, estimate)

    def gap(value):
        return top - _profile_log_likelihood(result, k, value) - drop

    lo_b, hi_b = result.intervals[parameter]
    ends = []
    for sign, width in ((-1.0, estimate - lo_b), (1.0, hi_b - estimate)):
        step = max(abs(width), 1e-3 * max(abs(estimate), 1e-12), 1e-12) / 2.0
        inner, end = estimate, math.nan
        for _ in range(40):
            outer = estimate + sign * step
            if gap(outer) > 0.0:
                end = optimize.brentq(
                    gap, min(inner, outer), max(inner, outer), xtol=1e-10 * max(abs(estimate), 1.0)
                )
                break
            inner, step = outer, 2.0 * step
        ends.append(end if math.isfinite(end) else sign * math.inf)
    return ends[0], ends[1]


def return_level(result: Fit, exceedance_probability: float) -> tuple[float, tuple[float, float]]:
    """The level ``x_p`` with ``P(X > x_p) = exceedance_probability`` under the fit, and its
    interval at the fit's confidence (the same quantile of every bootstrap refit, percentile
    interval). For ``gpd`` the probability is that of an exceedance of the threshold (a peak
    over it), not of any impact."""
    p = float(exceedance_probability)
    if not 0.0 < p < 1.0:
        raise ValueError(f"exceedance_probability must be in (0, 1), got {p!r}")
    level = float(result.frozen().isf(p))
    boot = np.empty(0)
    if result.bootstrap.size:
        arguments = _arguments(result.family, result.bootstrap.T, result.threshold)
        boot = np.asarray(FAMILIES[result.family][0].isf(p, *arguments), float).ravel()
    boot = boot[np.isfinite(boot)]
    alpha = (1.0 - result.confidence) / 2.0
    if boot.size == 0:
        return level, (math.nan, math.nan)
    return level, (float(np.quantile(boot, alpha)), float(np.quantile(boot, 1 - alpha)))


def compare_samples(
    simulated: ArrayLike,
    measured: ArrayLike,
    confidence: float = 0.9,
    seed: int = 0,
    bootstrap=2000,
) -> dict[str, float]:
    """A simulated ensemble against measured repetitions of the same load: the two-sample
    Anderson-Darling (``scipy.stats.anderson_ksamp``, its p-value capped to [0.001, 0.25] by
    scipy) and Kolmogorov-Smirnov (``scipy.stats.ks_2samp``, exact for small samples) p-values,
    and the ratio of the medians (simulated / measured) with a percentile interval from a seeded
    bootstrap of both samples.  Raises ValueError for fewer than 2 simulated or 5 measured
    values."""
    import warnings

    sim = np.asarray(simulated, float).ravel()
    meas = np.asarray(measured, float).ravel()
    sim, meas = sim[np.isfinite(sim)], meas[np.isfinite(meas)]
    if sim.size < 2 or meas.size < 5:
        raise ValueError(
            f"a comparison needs at least 2 simulated and 5 measured values, got {sim.size} "
            f"and {meas.size}"
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the capped p-value warns
        ad = stats.anderson_ksamp([sim, meas])
    rng = np.random.default_rng(seed)
    ratios = np.array(
        [
            np.median(rng.choice(sim, sim.size)) / np.median(rng.choice(meas, meas.size))
            for _ in range(bootstrap)
        ]
    )
    alpha = (1.0 - confidence) / 2.0
    return {
        "members": int(sim.size),
        "repetitions": int(meas.size),
        "ad_p_value": float(ad.pvalue),
        "ks_p_value": float(stats.ks_2samp(sim, meas).pvalue),
        "median_ratio": float(np.median(sim) / np.median(meas)),
        "median_ratio_lo": float(np.quantile(ratios, alpha)),
        "median_ratio_hi": float(np.quantile(ratios, 1.0 - alpha)),
    }


def detection_power(
    measured: ArrayLike, members: int, shift: float, alpha: float = 0.05, trials=400, seed=0
) -> float:
    """The power of the two-sample KS test at level ``alpha`` to tell an ensemble of ``members``
    values from the measured repetitions when the loads are scaled by ``1 + shift``: the
    fraction of ``trials`` seeded draws (``members`` values resampled from the measured ones and
    scaled) that the test rejects against the measured sample.  A resampled ensemble carries
    the measured scatter, so this is the power for a model with the right scatter and a biased
    median."""
    meas = np.asarray(measured, float).ravel()
    meas = meas[np.isfinite(meas)]
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(trials):
        sample = rng.choice(meas, members) * (1.0 + shift)
        hits += stats.ks_2samp(sample, meas).pvalue < alpha
    return hits / trials


def members_to_detect(
    measured: ArrayLike, shift: float, power: float = 0.8, alpha: float = 0.05, seed=0
) -> int | None:
    """The smallest ensemble (from 2 to 200 members, doubling then bisecting) whose
    :func:`detection_power` for ``shift`` reaches ``power``; None when 200 do not."""
    lo, hi = 1, 2
    while detection_power(measured, hi, shift, alpha, seed=seed) < power:
        lo, hi = hi, hi * 2
        if hi > 200:
            return None if detection_power(measured, 200, shift, alpha, seed=seed) < power else 200
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if detection_power(measured, mid, shift, alpha, seed=seed) >= power:
            hi = mid
        else:
            lo = mid
    return hi


def fit_table(sample: ArrayLike, families=None, exceedance_probability=0.01, **options):
    """One row per family (default: every family but ``gpd``): the fitted parameters, the
    Anderson-Darling p-value and the level exceeded with ``exceedance_probability`` with its
    interval (:func:`fit`, :func:`return_level`; ``options`` go to :func:`fit`)."""
    import pandas as pd

    rows = []
    for family in families or [f for f in FAMILIES if f != "gpd"]:
        result = fit(sample, family, **options)
        level, (lo, hi) = return_level(result, exceedance_probability)
        rows.append(
            {
                "family": family,
                "n": result.n,
                "parameters": ", ".join(f"{k} {v:.4g}" for k, v in result.parameters.items()),
                "ad_p_value": result.ad_p_value,
                "return_level": level,
                "return_level_lo": lo,
                "return_level_hi": hi,
            }
        )
    return pd.DataFrame(rows)


def grouped_fit_table(
    frame, group: str = "impact", value: str = "peak_pa", families=None, **options
):
    """:func:`fit_table` per group of a long table (default: per ``impact`` of the ``peak_pa``
    column, the layout of :func:`solver.analysis.experiments.spheric10_measured_peaks`), with
    the group as the first column; ``options`` go to :func:`fit_table`."""
    import pandas as pd

    parts = []
    for key, sub in frame.groupby(group, sort=True):
        table = fit_table(sub[value].to_numpy(float), families, **options)
        table.insert(0, group, key)
        parts.append(table)
    return pd.concat(parts, ignore_index=True)


#: the measured samples ``--measured NAME`` fits, by name: (loader in
#: solver.analysis.experiments, its group column)
MEASURED = {"spheric10": ("spheric10_measured_peaks", "impact")}


def main(argv=None) -> int:
    """``python -m solver.analysis.loads RUN.nc [RUN.nc ...] --probe NAME``: the impact table of
    the probe in every run (:func:`solver.analysis.impacts.impact_table`, pooled over the runs)
    and the fits of its peaks (:func:`fit_table`); ``--measured spheric10``: the fits of the
    measured SPHERIC 10 repetitions per impact (:func:`grouped_fit_table`)."""
    import argparse

    import pandas as pd
    import xarray as xr

    from solver.analysis import impacts

    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="*", help="run.nc files of python -m solver run")
    parser.add_argument("--probe", help="probe (or sensor face) name")
    parser.add_argument(
        "--measured",
        choices=sorted(MEASURED),
        help="fit the measured repetitions instead (spheric10: per impact, 102 each)",
    )
    parser.add_argument(
        "--variable", default="pressure", help="pressure (default) or sensor_pressure"
    )
    parser.add_argument("--threshold", type=float, default=None, help="impact threshold (Pa)")
    parser.add_argument(
        "--merge-gap", type=float, default=impacts.MERGE_GAP, help="declustering gap (s)"
    )
    parser.add_argument("--families", nargs="*", default=None, choices=sorted(FAMILIES))
    parser.add_argument("--exceedance", type=float, default=0.01)
    parser.add_argument("--bootstrap", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.measured:
        from solver.analysis import experiments

        loader, group = MEASURED[args.measured]
        table = grouped_fit_table(
            getattr(experiments, loader)(),
            group,
            families=args.families,
            exceedance_probability=args.exceedance,
            seed=args.seed,
            bootstrap=args.bootstrap,
            gof_bootstrap=args.bootstrap,
        )
        print(table.to_csv(index=False, float_format="%.6g"), end="")
        return 0
    if not args.runs or not args.probe:
        parser.error("give RUN.nc files and --probe NAME, or --measured NAME")
    tables = []
    for path in args.runs:
        with xr.open_dataset(path) as ds:
            dim = "probe" if args.variable == "pressure" else "sensor"
            if args.variable not in ds or args.probe not in ds[dim].values:
                parser.error(f"{path}: no {args.variable} at {dim} {args.probe!r}")
            series = ds[args.variable].sel({dim: args.probe})
            table = impacts.impact_table(
                ds["time"].values, series.values, args.threshold, args.merge_gap
            )
        tables.append(table.assign(run=path))
    table = pd.concat(tables, ignore_index=True)
    print(table.to_csv(index=False, float_format="%.6g"), end="")
    if len(table) < 5:
        print(f"# {len(table)} impacts: too few to fit (at least 5)")
        return 0
    fits = fit_table(
        table["peak_pressure"].to_numpy(),
        args.families,
        args.exceedance,
        seed=args.seed,
        bootstrap=args.bootstrap,
        gof_bootstrap=args.bootstrap,
    )
    print()
    print(fits.to_csv(index=False, float_format="%.6g"), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
