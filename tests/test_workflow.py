"""The Snakemake study workflow: DAG per variant, config validation, SLURM profile, lint, and
the study-level analysis helpers (observed order, ensemble members, status parsing). The band
check itself is tested in tests/test_statistics.py.

The quick study itself runs end to end in ``.ci/run`` (after pytest), not here.
"""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

import study

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
SNAKEMAKE = shutil.which("snakemake")


def snakemake(*args, timeout=300):
    assert SNAKEMAKE, "snakemake is pinned in environment.txt"
    return subprocess.run(
        [SNAKEMAKE, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout
    )


def expected_runs(variant):
    """results/<case>/<method>/l0_<mm>/run.nc of every case x spacing x method of a variant,
    with the ensemble members ``<case>_member<k>`` of cases with ``realizations``."""
    spec = CONFIG["variants"][variant]
    cases = dict(spec["cases"])
    for name, case in spec["cases"].items():
        spacings = case.get("member_spacings_mm", case["spacings_mm"])
        for k in range(1, case.get("realizations", 1)):
            cases[f"{name}_member{k}"] = {**case, "spacings_mm": spacings}
    for test, case in spec["stability"].items():
        if "sweep" in case:
            for value in case["sweep"]["values"]:
                cases[f"stability_{test}_{value:g}"] = case
        else:
            cases[f"stability_{test}"] = case
    return {
        f"results/{name}/{method}/l0_{study.spacing_label(l0)}/run.nc"
        for name, case in cases.items()
        for method in spec["methods"]
        for l0 in case["spacings_mm"]
    }


def dry_run_outputs(*args):
    result = snakemake("-n", "-F", "--config", *args)
    assert result.returncode == 0, result.stdout + result.stderr
    text = result.stdout + result.stderr
    return set(re.findall(r"(results/\S+/run\.nc)", text)), text


@pytest.mark.parametrize("variant", ["quick", "default", "full"])
def test_dag_has_every_case_spacing_method(variant):
    outputs, text = dry_run_outputs(f"study={variant}")
    assert outputs == expected_runs(variant)
    for rule in ("study_report", "check_baselines", "fig1_dambreak", "stability_figure"):
        assert re.search(rf"^{rule}\s+1$", text, re.M), rule
    jobs = re.search(r"^simulate\s+(\d+)$", text, re.M)
    assert jobs and int(jobs.group(1)) == len(expected_runs(variant))


def test_every_variant_runs_the_three_methods_and_the_stability_tests():
    for name, variant in CONFIG["variants"].items():
        assert set(variant["methods"]) == {"original", "subflow", "stabilised"}, name
        assert {"courant", "long_rest", "double_amplitude", "resonance", "roof_slam"} <= set(
            variant["stability"]
        ), name
        assert {"dambreak", "dambreak_lobovsky", "sloshing_T1.3", "sloshing_T1.7"} <= set(
            variant["cases"]
        ), name
    default = CONFIG["variants"]["default"]
    assert default["stability"]["long_rest"]["end"] >= 30
    sweep = default["stability"]["courant"]["sweep"]["values"]
    assert min(sweep) == 0.05 and max(sweep) == 0.8
    full = CONFIG["variants"]["full"]["cases"]
    assert 1.25 in full["sloshing_T1.3"]["spacings_mm"]
    assert full["sloshing_T1.3"]["periods"] == 18


@pytest.mark.parametrize(
    "args, message",
    [
        (["bogus_key=1"], "bogus_key"),
        (["study=nope"], "nope"),
    ],
)
def test_bad_config_is_one_line_error(args, message):
    result = snakemake("-n", "--config", *args)
    assert result.returncode != 0
    text = result.stdout + result.stderr
    lines = [ln for ln in text.splitlines() if "config error" in ln]
    assert len(lines) == 1 and message in lines[0], text


def test_bad_case_key_rejected(tmp_path):
    config = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
    config["variants"]["quick"]["cases"]["dambreak"]["spacing"] = 3
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    result = snakemake("-n", "--configfile", str(path), "--config", "study=quick")
    assert result.returncode != 0
    text = result.stdout + result.stderr
    assert "config error" in text and "'spacing' was unexpected" in text, text


def test_slurm_profile_dry_run():
    result = snakemake("-n", "-F", "--profile", "workflow/profiles/slurm", "--config", "study=full")
    assert result.returncode == 0, result.stdout + result.stderr
    assert re.search(r"^simulate\s+\d+$", result.stdout + result.stderr, re.M)


def test_lint_clean_apart_from_conda_notices():
    result = snakemake("--lint")
    text = result.stdout + result.stderr
    titles = re.findall(r"^\s+\* (.+?):?$", text, re.M)
    assert titles, text  # the conda/container notice is always there
    others = [t for t in titles if not re.search(r"conda environment or container", t)]
    assert not others, text


def test_observed_order_richardson_and_reference():
    h = np.array([4.0, 2.0, 1.0])
    f = 1.0 + 0.5 * h**2
    result = study.observed_order(h, f)
    assert result["method"] == "richardson"
    assert result["order"] == pytest.approx(2.0, rel=1e-6)
    assert result["extrapolated"] == pytest.approx(1.0, rel=1e-6)
    # unequal ratios
    h = np.array([5.0, 3.5, 2.5])
    result = study.observed_order(h, 2.0 - 0.3 * h**1.5)
    assert result["order"] == pytest.approx(1.5, rel=1e-6)
    assert result["extrapolated"] == pytest.approx(2.0, rel=1e-6)
    # against a reference value (fit of the error)
    result = study.observed_order(h, 0.2 * h, reference_value=0.0)
    assert result["method"] == "reference" and result["order"] == pytest.approx(1.0)
    # non-monotone or too few
    assert np.isnan(study.observed_order(h, [1.0, 2.0, 1.5])["order"])
    assert np.isnan(study.observed_order([2.0, 1.0], [1.0, 1.1])["order"])
    assert np.isnan(study.observed_order(h, [1.0, np.nan, 1.5])["order"])


def test_parse_status():
    assert study.parse_status("completed")["stable"]
    parsed = study.parse_status("unstable: non-finite sub-flow velocity at t=0.3125")
    assert not parsed["stable"]
    assert parsed["failure_time_s"] == pytest.approx(0.3125)
    assert parsed["failure_reason"] == "non-finite sub-flow velocity"


def test_baseline_ensemble_runs_only_the_regression_cases_with_their_own_seeds():
    """`update_baselines` runs `baseline_realizations` members of each regression case at its
    spacing, with seeds from 1001 (none of them a study member)."""
    result = snakemake("-n", "-F", "update_baselines", "--config", "study=quick")
    assert result.returncode == 0, result.stdout + result.stderr
    runs = set(re.findall(r"(results/\S+/run\.nc)", result.stdout + result.stderr))
    quick = CONFIG["variants"]["quick"]
    count = quick["regression"]["baseline_realizations"]
    expected = {
        f"results/{case}_member{seed}/{method}/l0_{study.spacing_label(l0)}/run.nc"
        for case, l0 in quick["regression"]["cases"].items()
        for seed in range(1001, 1001 + count)
        for method in quick["methods"]
    }
    assert runs == expected


def test_regression_case_must_be_a_study_run(tmp_path):
    config = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
    config["variants"]["quick"]["regression"]["cases"]["sloshing_T1.3"] = 7
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    result = snakemake("-n", "--configfile", str(path), "--config", "study=quick")
    text = result.stdout + result.stderr
    assert result.returncode != 0 and "regression.cases.sloshing_T1.3=7" in text, text


def test_members_differ_only_by_the_start_perturbation():
    case = CONFIG["variants"]["quick"]["cases"]["sloshing_T1.3"]
    exact = study.build_scene(case, "original", 10)
    member = study.build_scene({**case, "member": 3}, "original", 10)
    assert exact["fluid"]["perturbation"] == 0
    assert member["fluid"]["perturbation"] == study.ENSEMBLE_PERTURBATION
    assert member["fluid"]["seed"] == 3
    member["fluid"].update(perturbation=0, seed=exact["fluid"]["seed"])
    assert member == exact


def test_run_overrides_periods_resonance_and_snapshots():
    case = CONFIG["variants"]["default"]["stability"]["roof_slam"]
    overrides = study.run_overrides(case, "original", 10)
    scene = study.build_scene(case, "original", 10)
    from solver.analysis.theory import sloshing_natural_period

    assert scene["motion"]["period"] == pytest.approx(sloshing_natural_period(0.6, 0.24), 1e-5)
    assert scene["time"]["end"] == pytest.approx(6 * scene["motion"]["period"], 1e-5)
    assert scene["resolution"]["l0"] == pytest.approx(0.01)
    assert all(t <= scene["time"]["end"] for t in scene["snapshots"])
    assert "method=original" in overrides
    quick = CONFIG["variants"]["quick"]["cases"]["sloshing_T1.3"]
    scene = study.build_scene(quick, "subflow", 10)
    assert scene["method"] == "subflow"
    assert scene["time"]["end"] == pytest.approx(quick["periods"] * 1.3)


def _ensemble(medians, spreads, completed):
    """An ensemble table (statistics.ensemble_table columns) of one statistic at 14, 12, 10 mm."""
    return pd.DataFrame(
        {
            "case": "sloshing_T1.3",
            "method": "original",
            "l0_mm": [14.0, 12.0, 10.0],
            "statistic": "impulse_median",
            "members": completed,
            "completed": completed,
            "median": medians,
            "spread": spreads,
        }
    )


def test_convergence_verdict_uses_the_spread_where_only_one_spacing_has_an_ensemble():
    # f = 1 + h^2 / 100 at h = 14, 12, 10 mm: differences 0.52 and 0.44, Richardson order 2
    h = np.array([14.0, 12.0, 10.0])
    medians = 1.0 + h**2 / 100.0
    # an ensemble at 14 mm only, spread 0.1: 2 sqrt(2) 0.1 = 0.28 < 0.44, resolved
    row = study.convergence_table(_ensemble(medians, [0.1, np.nan, np.nan], [2, 1, 1])).iloc[0]
    assert row["order"] == pytest.approx(2.0, rel=1e-6)
    assert row["verdict"] == "order 2 (spread from 1 of 3 spacings)"
    # spread 0.2 at 14 mm: 0.57 > 0.44, the change is within the scatter at the other spacings
    row = study.convergence_table(_ensemble(medians, [0.2, np.nan, np.nan], [2, 1, 1])).iloc[0]
    assert row["verdict"] == "within ensemble spread (spread from 1 of 3 spacings)"
    # no ensemble anywhere: the order, marked as such
    row = study.convergence_table(_ensemble(medians, [np.nan] * 3, [1, 1, 1])).iloc[0]
    assert row["verdict"] == "order 2 (1 member)"


def test_measured_case_must_be_a_case_and_fig6_draws_it(tmp_path):
    config = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
    config["variants"]["quick"]["measured_case"] = "no_such_case"
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    result = snakemake("-n", "--configfile", str(path), "--config", "study=quick")
    text = result.stdout + result.stderr
    assert result.returncode != 0
    assert "variants.quick.measured_case='no_such_case' is not a case" in text, text
    # the quick study's Fig. 6 reads the 18-period runs of its measured case
    result = snakemake("-n", "-F", "fig6_sloshing_T13", "--config", "study=quick")
    text = result.stdout + result.stderr
    assert result.returncode == 0, text
    assert "results/sloshing_T1.3_measured/subflow/l0_15/run.nc" in text, text
