"""Score a simulated wall pressure against a measured phase-folded trace (issue 18).

The procedure is the one the published scores on the Hu, Kashiwagi & Kishev (2004) trace use
(data/experiments/hu_kashiwagi_kishev_2004/README.md), so the project's numbers compare with
them:

1. phase-average the simulated pressure over forcing periods 13-18, ``t in [12 T, 18 T)``, on
   200 phase bins: bin j holds the samples whose phase ``(t / T) mod 1`` lies in
   ``[j / 200, (j + 1) / 200)``, and its value is their mean (:func:`bin_average`);
2. interpolate the measured trace onto the same bins, periodically;
3. clip both at 2500 Pa (the chart the trace was digitised from is clipped there);
4. align the simulation by the circular shift of whole bins that maximises the cross-correlation
   of the two curves with their means removed (the trace's phase origin is arbitrary);
5. impulse error = mean(sim) / mean(measured) - 1 and RMS = sqrt(mean((sim - measured)^2));
6. the wet phase: the same two errors over the bins where the clipped measured trace reads at
   least :data:`WET_THRESHOLD_PA` only, on the curves aligned in step 4 (the alignment is that
   of the whole period): wet impulse error = sum(sim) / sum(measured) - 1 and wet RMS =
   sqrt(mean((sim - measured)^2)) over those bins. Between impacts the trace reads 80-100 Pa
   where every simulated P1 is out of the water; that dry-phase offset is about 10 % of the
   trace's period mean and enters the whole-period impulse error as a deficit no simulation
   can close (:func:`dry_phase_offset` measures it). Step 6 is the project's, not part of the
   published procedure: the published scores are those of step 5.

Bin means, not the series interpolated at the bin centres: one point per period and bin makes
the score of a spiky pressure depend on where its samples fall (measured: docs/measured.md).

The impulse error is the error of the impulse per period (the period mean of the pressure times
T), the RMS error is in Pa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solver.analysis import peaks

#: forcing periods scored: indices 12..17, i.e. periods 13-18, t in [12 T, 18 T)
SCORED_PERIODS = tuple(range(12, 18))
#: phase bins of the phase average
SCORE_BINS = 200
#: both curves are clipped here, Pa (the upper edge of the published chart)
SCORE_CLIP_PA = 2500.0
#: the wet phase (step 6): the phase bins where the measured trace reads at least this, Pa.
#: Above the 80-100 Pa dry-phase level of the trace between impacts, where a simulated P1 is
#: out of the water (its bins there read 43-105 Pa), far below its 1.8 kPa peaks
WET_THRESHOLD_PA = 150.0


@dataclass(frozen=True)
class Score:
    """The score of one simulated series against a measured trace.

    ``phase`` the bin centres, ``simulated`` the aligned, clipped phase average of the
    simulation and ``measured`` the clipped measured trace on the bins (Pa); ``shift_bins``
    the circular shift applied to the simulation (``simulated[j] = raw[(j + shift) % n]``);
    ``impulse_error`` (fraction) and ``rms_pa`` over the whole period (step 5);
    ``wet_impulse_error`` (sum of ``simulated`` over the wet bins / sum of ``measured`` over
    them - 1, a fraction) and ``wet_rms_pa`` (RMS of ``simulated - measured`` over the wet
    bins, Pa) over the wet phase (step 6: the bins where ``measured`` >= ``wet_threshold_pa``),
    on the same aligned curves; NaN when no bin is wet.
    """

    phase: np.ndarray
    simulated: np.ndarray
    measured: np.ndarray
    shift_bins: int
    impulse_error: float
    rms_pa: float
    wet_impulse_error: float = math.nan
    wet_rms_pa: float = math.nan
    wet_threshold_pa: float = WET_THRESHOLD_PA

    @property
    def shift_phase(self) -> float:
        """The shift as a fraction of the period, in [-1/2, 1/2)."""
        n = self.phase.size
        return float(((self.shift_bins + n // 2) % n - n // 2) / n)


def bin_average(
    time: np.ndarray,
    pressure: np.ndarray,
    period: float,
    periods=SCORED_PERIODS,
    n_bins: int = SCORE_BINS,
) -> tuple[np.ndarray, np.ndarray]:
    """Step 1: ``(bin centres, mean pressure per bin)`` over the samples with ``t`` in
    ``[first period T, (last + 1) T)`` of ``periods``; bin j holds the samples whose phase
    ``(t / T) mod 1`` lies in ``[j, j + 1) / n_bins`` (uniform samples: each weighs the same).
    ValueError when a bin gets no sample (an output interval longer than ``T / n_bins``)."""
    time = np.asarray(time, float)
    pressure = np.asarray(pressure, float)
    n_bins = int(n_bins)
    start, end = min(periods) * period, (max(periods) + 1) * period
    inside = (time >= start - 1e-9 * period) & (time < end - 1e-9 * period)
    phase = np.mod(time[inside] / period, 1.0)
    index = np.minimum((phase * n_bins).astype(int), n_bins - 1)
    count = np.bincount(index, minlength=n_bins)
    if np.any(count == 0):
        raise ValueError(
            f"{int(np.sum(count == 0))} of {n_bins} phase bins hold no sample: the output "
            f"interval must be shorter than T / {n_bins} = {period / n_bins:.4g} s"
        )
    centres = (np.arange(n_bins) + 0.5) / n_bins
    return centres, np.bincount(index, weights=pressure[inside], minlength=n_bins) / count


def measured_on_bins(phase: np.ndarray, pressure: np.ndarray, n_bins: int = SCORE_BINS):
    """A phase-folded trace (phase in [0, 1)) linearly interpolated onto the bin centres
    ``(j + 1/2) / n_bins``, periodic in phase (step 2)."""
    centres = (np.arange(int(n_bins)) + 0.5) / int(n_bins)
    return centres, np.interp(centres, np.asarray(phase, float), np.asarray(pressure, float), 1.0)


def best_circular_shift(simulated: np.ndarray, measured: np.ndarray) -> int:
    """The shift s maximising sum_j (x[(j + s) % n] - mean x)(y[j] - mean y) (step 4); the
    smallest s on a tie."""
    x = np.asarray(simulated, float) - np.mean(simulated)
    y = np.asarray(measured, float) - np.mean(measured)
    if x.shape != y.shape:
        raise ValueError(f"curves of {x.size} and {y.size} bins cannot be aligned")
    # c[s] = sum_j x[j + s] y[j], every s at once through the FFT (circular correlation);
    # rounded so that shifts equal but for the FFT's round-off tie and the smallest wins
    correlation = np.fft.irfft(np.fft.rfft(x) * np.conj(np.fft.rfft(y)), n=x.size)
    scale = max(float(np.max(np.abs(correlation))), 1e-300)
    return int(np.argmax(np.round(correlation / scale, 12)))


def dry_phase_offset(measured: np.ndarray, threshold: float = WET_THRESHOLD_PA) -> dict:
    """The dry-phase offset of a measured trace on the phase bins (``measured_on_bins``;
    pass the clipped one, ``Score.measured``, for the score's own numbers). The dry bins are
    those below ``threshold`` Pa, the wet ones the rest (step 6). Returns

    - ``share``: the part of the trace's period mean contributed by the dry bins, sum over the
      dry bins / sum over all bins (a fraction; what a simulation that is exact on the wet
      phase and 0 on the dry phase has as whole-period impulse error, with the sign flipped);
    - ``level_pa``: the mean measured pressure over the dry bins, Pa (NaN when none is dry);
    - ``wet_fraction``: the fraction of the bins that are wet.
    """
    measured = np.asarray(measured, float)
    wet = measured >= threshold
    total = float(np.sum(measured))
    dry_sum = float(np.sum(measured[~wet]))
    return {
        "share": dry_sum / total if total != 0 else math.nan,
        "level_pa": float(np.mean(measured[~wet])) if np.any(~wet) else math.nan,
        "wet_fraction": float(np.mean(wet)) if measured.size else math.nan,
    }


def score_curves(
    phase: np.ndarray,
    simulated: np.ndarray,
    measured: np.ndarray,
    clip: float = SCORE_CLIP_PA,
    wet_threshold: float = WET_THRESHOLD_PA,
) -> Score:
    """Steps 3-6 on two curves already on the same bins."""
    simulated = np.minimum(np.asarray(simulated, float), clip)
    measured = np.minimum(np.asarray(measured, float), clip)
    shift = best_circular_shift(simulated, measured)
    aligned = np.roll(simulated, -shift)
    mean_measured = float(np.mean(measured))
    # step 6: the wet bins of the measured trace, on the curves aligned over the whole period
    wet = measured >= wet_threshold
    wet_measured = float(np.sum(measured[wet]))
    return Score(
        phase=np.asarray(phase, float),
        simulated=aligned,
        measured=measured,
        shift_bins=shift,
        impulse_error=float(np.mean(aligned)) / mean_measured - 1.0
        if mean_measured != 0
        else math.nan,
        rms_pa=float(np.sqrt(np.mean((aligned - measured) ** 2))),
        wet_impulse_error=float(np.sum(aligned[wet])) / wet_measured - 1.0
        if wet_measured != 0
        else math.nan,
        wet_rms_pa=float(np.sqrt(np.mean((aligned[wet] - measured[wet]) ** 2)))
        if np.any(wet)
        else math.nan,
        wet_threshold_pa=float(wet_threshold),
    )


def scorable(time: np.ndarray, period: float) -> bool:
    """Whether a record covers the scored periods to half a sample (peaks.period_windows)."""
    time = np.asarray(time, float)
    if time.size < 2:
        return False
    covered = {round(t0 / period) for t0, _ in peaks.period_windows(time, period)}
    return set(SCORED_PERIODS) <= covered


def score_series(
    time: np.ndarray,
    pressure: np.ndarray,
    period: float,
    measured_phase: np.ndarray,
    measured_pressure: np.ndarray,
    n_bins: int = SCORE_BINS,
    clip: float = SCORE_CLIP_PA,
) -> Score:
    """The whole procedure (steps 1-5) on a simulated series ``(time s, pressure Pa)`` that
    covers 18 forcing periods from t = 0 and a phase-folded measured trace.

    Raises ValueError when the record does not cover t in [12 T, 18 T).
    """
    time = np.asarray(time, float)
    if not scorable(time, period):
        end = time[-1] if time.size else math.nan
        raise ValueError(
            f"the record ends at t = {end:.4g} s, before 18 forcing periods "
            f"({18 * period:.4g} s): it cannot be scored over periods 13-18"
        )
    phase, simulated = bin_average(time, pressure, period, SCORED_PERIODS, n_bins)
    _, measured = measured_on_bins(measured_phase, measured_pressure, n_bins)
    return score_curves(phase, simulated, measured, clip)


#: the pressure variables of a run scored, with the method label of each: a run's own pressure
#: and, in a sub-flow run, the MPS pressure of eqs. (1)-(7) on the same particles
SCORED_VARIABLES = {"pressure": "", "pressure_mps": "_mps"}


def p1_probes(ds) -> list[str]:
    """The run's probes at the measured sensor P1 (``P1``, ``P1_left``, ``P1_right``, ...)."""
    return [str(p) for p in ds["probe"].values if str(p).split("_")[0] == "P1"]


def score_run(ds, measured) -> list[dict]:
    """Score every P1 probe (``P1``, ``P1_left``, ``P1_right``, ...) of a sloshing run covering
    18 forcing periods against a measured series (:class:`experiments.MeasuredSeries`, phase-
    folded), for each pressure of :data:`SCORED_VARIABLES` the run has. One row per probe and
    variable: ``probe, variable, suffix, impulse_error, rms_pa`` (whole period, step 5),
    ``wet_impulse_error, wet_rms_pa`` (the wet phase, step 6), ``shift_phase``, plus ``score``
    (the :class:`Score`). Empty when the run does not cover 18 periods."""
    import json

    scene = json.loads(ds.attrs["scene_json"])
    period = float(scene["motion"]["period"])
    if measured.kind != "phase":
        raise ValueError("the score needs a phase-folded measured series")
    time = ds["time"].values.astype(float)
    rows = []
    probes = p1_probes(ds)
    for variable, suffix in SCORED_VARIABLES.items():
        if variable not in ds:
            continue
        for probe in probes:
            pressure = ds[variable].sel(probe=probe).values.astype(float)
            finite = np.isfinite(pressure)
            if not scorable(time[finite], period):
                continue
            score = score_series(
                time[finite], pressure[finite], period, measured.abscissa, measured.pressure
            )
            rows.append(
                {
                    "probe": probe,
                    "variable": variable,
                    "suffix": probe.removeprefix("P1") + suffix,
                    "impulse_error": score.impulse_error,
                    "rms_pa": score.rms_pa,
                    "wet_impulse_error": score.wet_impulse_error,
                    "wet_rms_pa": score.wet_rms_pa,
                    "shift_phase": score.shift_phase,
                    "score": score,
                }
            )
    return rows


def main(argv=None) -> int:
    """``python -m solver.analysis.scoring RUN.nc ...``: the scores of sloshing runs against
    the measured trace of their scene, one row per run, probe and pressure: the whole-period
    ``impulse_error`` and ``rms_pa`` (step 5), the wet-phase ``wet_impulse_error`` and
    ``wet_rms_pa`` (step 6) and the alignment ``shift_phase``; then one line per measured trace
    with its dry-phase offset (:func:`dry_phase_offset`)."""
    import argparse
    import json
    import sys

    import pandas as pd
    import xarray as xr

    from solver.analysis.experiments import find_measured_series

    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run.nc files of python -m solver run")
    args = parser.parse_args(argv)
    rows, offsets = [], {}
    for path in args.runs:
        with xr.open_dataset(path) as ds:
            scene = json.loads(ds.attrs["scene_json"])
            measured = find_measured_series(scene["name"], "P1")
            if measured is None:
                print(f"{path}: no measured series for {scene['name']}", file=sys.stderr)
                continue
            found = score_run(ds.load(), measured)
            if found:  # the clipped trace on the bins, as scored
                offsets.setdefault(scene["name"], found[0]["score"].measured)
            else:
                print(f"{path}: does not cover 18 forcing periods", file=sys.stderr)
            for row in found:
                rows.append(
                    {
                        "run": path,
                        "method": scene["method"],
                        "l0_mm": round(float(ds.attrs["l0"]) * 1e3, 3),
                        **{k: v for k, v in row.items() if k not in ("score", "suffix")},
                    }
                )
    if rows:
        with pd.option_context("display.width", 200, "display.max_colwidth", 60):
            print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        for name, trace in offsets.items():
            dry = dry_phase_offset(trace)
            print(
                f"dry phase of the measured {name} P1 trace (bins below {WET_THRESHOLD_PA:g} Pa, "
                f"clipped at {SCORE_CLIP_PA:g} Pa): {dry['share']:.1%} of its period mean, "
                f"mean {dry['level_pa']:.0f} Pa, wet fraction {dry['wet_fraction']:.1%}"
            )
    return 0 if rows else 1


if __name__ == "__main__":
    raise SystemExit(main())
