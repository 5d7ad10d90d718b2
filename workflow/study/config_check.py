"""Validation of the study configuration (workflow/config/config.yaml) with one-line errors.

The JSON schema ``config.schema.yaml`` (beside this module, package data of :mod:`study`) is
applied with Snakemake's ``snakemake.utils.validate`` (which also fills the schema defaults); its
multi-line report is cut to the one line that names the key, the value and the rule.  The
workflow (``common.smk``) and the fuzz tests call the same function.
"""

from importlib.resources import files

SCHEMA = files("study") / "config.schema.yaml"
"""The study configuration's JSON schema (found as package data, installed or editable)."""


class StudyConfigError(ValueError):
    """A study configuration the schema rejects; the message is one line."""


def validate_study_config(config, schema=SCHEMA):
    """Validate ``config`` in place; raise :class:`StudyConfigError` with one line if invalid."""
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    try:
        validate(config, str(schema))
    except WorkflowError as error:
        text = str(error)
        first = next((ln for ln in text.splitlines() if "ValidationError" in ln), None)
        message = first.split("ValidationError:", 1)[1].strip() if first else text
        message = " ".join(message.split())
        raise StudyConfigError(f"config error: {message}") from None
    variants = config.get("variants")
    if not isinstance(variants, dict) or config.get("study") not in variants:
        names = sorted(variants) if isinstance(variants, dict) else []
        raise StudyConfigError(
            f"config error: study={config.get('study')!r} is not one of {names} "
            "(workflow/config/config.yaml)"
        )
    from solver.methods import METHODS

    for name, variant in variants.items():
        for i, method in enumerate(variant["methods"]):
            if method not in METHODS:
                raise StudyConfigError(
                    f"config error: variants.{name}.methods.{i} = {method!r} is not a "
                    f"registered method: one of {', '.join(METHODS)} (solver.methods)"
                )
        cases = variant["cases"]
        for case, spec in cases.items():
            extra = set(map(float, spec.get("member_spacings_mm", []))) - set(
                map(float, spec["spacings_mm"])
            )
            if extra:
                raise StudyConfigError(
                    f"config error: variants.{name}.cases.{case}.member_spacings_mm has "
                    f"{sorted(extra)}, not in its spacings_mm {spec['spacings_mm']}"
                )
        if variant["measured_case"] not in cases:
            raise StudyConfigError(
                f"config error: variants.{name}.measured_case={variant['measured_case']!r} is "
                f"not a case of variants.{name}.cases ({', '.join(sorted(cases))})"
            )
        load_case = variant.get("load_statistics", {}).get("case")
        if load_case is not None and cases.get(load_case, {}).get("kind") != "irregular":
            irregular = sorted(c for c, spec in cases.items() if spec["kind"] == "irregular")
            raise StudyConfigError(
                f"config error: variants.{name}.load_statistics.case={load_case!r} is not a "
                f"case of kind irregular of variants.{name}.cases ({', '.join(irregular)})"
            )
        for case, l0 in variant["regression"]["cases"].items():
            if case not in cases:
                raise StudyConfigError(
                    f"config error: variants.{name}.regression.cases.{case} is not a case of "
                    f"variants.{name}.cases ({', '.join(sorted(cases))})"
                )
            if float(l0) not in [float(s) for s in cases[case]["spacings_mm"]]:
                raise StudyConfigError(
                    f"config error: variants.{name}.regression.cases.{case}={l0:g} is not one "
                    f"of its spacings_mm {cases[case]['spacings_mm']}"
                )
    return config
