# Configuration, validation and the list of runs of the chosen study variant.
import json
import math

from snakemake.exceptions import WorkflowError

from solver.methods import METHODS
from study.cases import run_case, spacing_label
from study.config_check import StudyConfigError, validate_study_config


configfile: "workflow/config/config.yaml"


def _validate_config():
    """Validate against the JSON schema; a bad config stops with one line."""
    try:
        validate_study_config(config)
    except StudyConfigError as error:
        raise WorkflowError(str(error)) from None


_validate_config()
STUDY = config["study"]
VARIANT = config["variants"][STUDY]
METHODS = VARIANT["methods"]
THREADS = VARIANT["threads"]
CASES = VARIANT["cases"]
#: the case the Fig. 6 comparison with the measured trace draws (18 forcing periods)
MEASURED_CASE = VARIANT["measured_case"]


def _expand_stability(tests):
    """Stability tests as runnable cases: a `sweep` gives one case per value."""
    cases = {}
    for test, spec in tests.items():
        if "sweep" in spec:
            base = {k: v for k, v in spec.items() if k != "sweep"}
            for value in spec["sweep"]["values"]:
                case = dict(base)
                case["set"] = list(base.get("set", [])) + [f"{spec['sweep']['key']}={value:g}"]
                case["test"] = test
                case["sweep_value"] = value
                cases[f"stability_{test}_{value:g}"] = case
        else:
            cases[f"stability_{test}"] = {**spec, "test": test}
    return cases


STABILITY = _expand_stability(VARIANT["stability"])
REGRESSION = VARIANT["regression"]


def _members(case, spec, members):
    """Ensemble members ``<case>_member<k>`` of a case: the same spec with ``member`` k (a
    start perturbation with seed k, study.cases.run_overrides); member 0 is the case
    itself. Baseline members (seeds from BASELINE_SEED) run only at the regression spacing."""
    return {f"{case}_member{k}": {**spec, "member": k, "ensemble": case} for k in members}


#: seeds of the baseline ensembles start here, so that no study member is a baseline member
BASELINE_SEED = 1001
MEMBERS = {}
for _name, _spec in CASES.items():
    _spacings = _spec.get("member_spacings_mm", _spec["spacings_mm"])
    _spec = {**_spec, "spacings_mm": _spacings}
    MEMBERS.update(_members(_name, _spec, range(1, int(_spec.get("realizations", 1)))))
BASELINE_MEMBERS = {}
for _name, _l0 in REGRESSION["cases"].items():
    _spec = {**CASES[_name], "spacings_mm": [_l0]}
    _seeds = range(BASELINE_SEED, BASELINE_SEED + int(REGRESSION["baseline_realizations"]))
    BASELINE_MEMBERS.update(_members(_name, _spec, _seeds))
#: the study's cases with their ensemble members (the figures and tables of the study)
ENSEMBLES = {**CASES, **MEMBERS}
ALL_CASES = {**ENSEMBLES, **STABILITY, **BASELINE_MEMBERS}


def run_dir(case, method, l0_mm):
    return f"results/{case}/{method}/l0_{spacing_label(l0_mm)}"


def runs(cases=None, kinds=None):
    """(case, method, l0 label) of every run of the given cases (default: the study's, with
    their members and the stability tests; baseline members only when asked for)."""
    out = []
    for name, spec in (cases or {**ENSEMBLES, **STABILITY}).items():
        if kinds and spec["kind"] not in kinds:
            continue
        for method in METHODS:
            for l0 in spec["spacings_mm"]:
                out.append((name, method, spacing_label(l0)))
    return out


def run_files(filename, cases=None, kinds=None):
    return [f"{run_dir(c, m, l)}/{filename}" for c, m, l in runs(cases, kinds)]


def case_of(wildcards):
    """The case of one run (study.cases.run_case): without the keys that list the runs, so that
    adding a spacing or a member does not rerun the runs that exist; `animation_frames` only
    for the finest run of member 0."""
    return run_case(ALL_CASES[wildcards.case], float(wildcards.l0))


def finest(case):
    return spacing_label(min(CASES[case]["spacings_mm"]))


def case_runs(case, filename, spacing=None, members=False):
    """Files of a case's runs (every method; one spacing or all; with its members or not)."""
    labels = [spacing] if spacing else [spacing_label(s) for s in CASES[case]["spacings_mm"]]
    names = [case] + ([m for m, s in MEMBERS.items() if s["ensemble"] == case] if members else [])
    out = []
    for name in names:
        ran = {spacing_label(s) for s in ALL_CASES[name]["spacings_mm"]}
        out += [f"{run_dir(name, m, h)}/{filename}" for m in METHODS for h in labels if h in ran]
    return out


# the load statistics (workflow/rules/loads.smk, study.loads)
LOADS = VARIANT.get("load_statistics", {})
IRREGULAR_CASES = [name for name, spec in CASES.items() if spec["kind"] == "irregular"]
LOAD_CASE = LOADS.get("case", IRREGULAR_CASES[0] if IRREGULAR_CASES else None)
ROLLING_CASES = [name for name, spec in CASES.items() if spec["kind"] == "rolling"]


#: the case kinds with impacts (a still column has none: its deep probes sit at rho g h)
IMPACT_KINDS = ["dambreak", "lobovsky", "sloshing", "rolling", "irregular"]


def impact_identities():
    """(case, ensemble, member, method, l0 label) of every study run with impacts, in
    run_files order."""
    return [
        (case, ENSEMBLES[case].get("ensemble", case), int(ENSEMBLES[case].get("member", 0)), m, l)
        for case, m, l in runs(ENSEMBLES, IMPACT_KINDS)
    ]


def figure_outputs(stem, caption, category):
    return {
        "png": report(f"reports/figures/{stem}.png", caption=caption, category=category),
        "pdf": f"reports/figures/{stem}.pdf",
        "csv": f"reports/figures/{stem}.csv",
    }


#: the resolved scene of each run, built once (resources and priority each ask for it)
_RUN_SCENES = {}


def _scene_of(wildcards):
    """The resolved scene of one run (study.cases.build_scene)."""
    from study.cases import build_scene

    key = (wildcards.case, wildcards.method, wildcards.l0)
    if key not in _RUN_SCENES:
        _RUN_SCENES[key] = build_scene(case_of(wildcards), wildcards.method, float(wildcards.l0))
    return _RUN_SCENES[key]


def runtime_minutes(wildcards, threads):
    """Generous runtime (min): the solver's estimated work (solver.cost.estimated_work, in
    original-method particle-steps) at 2e5 particle-steps/s per thread the run will use
    (solver.simulation.threads_for: fewer than the job's on a small scene), x3 for safety."""
    from solver.cost import estimated_work, particle_count
    from solver.simulation import threads_for

    scene = _scene_of(wildcards)
    rate = 2.0e5 * threads_for(particle_count(scene)[0], threads)
    return max(5, int(math.ceil(3 * estimated_work(scene) / rate / 60)))


#: priorities beside the solver jobs' (their work in million particle-steps: 5,863 for the
#: largest run of the full study, `subflow` at 1.25 mm): a job without inputs that should run
#: first, and the chain that runs once every run is in (impact tables, load fits, their figures)
FIRST_PRIORITY = 100000
TAIL_PRIORITY = 10000


def cost_priority(wildcards):
    """Scheduling priority: the estimated work in million original-method particle-steps
    (solver.cost.estimated_work: the sub-flow counts twice), so that the longest runs start
    first and do not end a `-j2` study on one core."""
    from solver.cost import estimated_work

    return round(estimated_work(_scene_of(wildcards)) / 1e6, 3)


def mem_mb(wildcards):
    """Memory (MB) asked of a scheduler: the solver's estimated peak of the run
    (solver.cost.estimate_bytes: the interpreter and compiled kernels, the particles' arrays,
    the output samples, snapshots), x1.5 for safety: the quick study's jobs peaked at 286-293 MB
    against estimates of about 320 MB, too thin a margin where a scheduler enforces it."""
    from solver.cost import estimate_bytes

    return int(math.ceil(1.5 * estimate_bytes(_scene_of(wildcards)) / 1e6))


wildcard_constraints:
    case="[A-Za-z0-9_.]+",
    method="|".join(METHODS),
    l0=r"[0-9.]+",
