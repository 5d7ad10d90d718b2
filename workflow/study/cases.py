"""Run set-up of the study: one (case, method, spacing) of the study configuration as a scene.

A *case* of the study configuration (``workflow/config/config.yaml``) names a built-in scene
and how to run it: ``scene``, ``kind`` (which metrics apply: ``dambreak``, ``lobovsky``,
``sloshing``, ``hydrostatic``), ``end`` (s) or ``periods`` (forcing periods, sloshing),
``output_interval`` (s), ``probe``, optional ``resonance`` (force at the linear natural period
T_1 of the tank and fill, :func:`solver.analysis.theory.sloshing_natural_period`), optional
``snapshots`` (else the scene's, dropped past the end), and ``set`` (extra ``key=value``
scene overrides). :func:`run_overrides` turns a case, a method and a spacing into the scene
overrides; :func:`build_scene` loads the scene; :func:`spacing_label` names the spacing in
result paths.
"""

from __future__ import annotations

from typing import Any

from solver.analysis import theory

#: start displacement of the fluid particles of ensemble members 1, 2, ... (in l0; member 0 is
#: the exact lattice): a displacement that stands for round-off
ENSEMBLE_PERTURBATION = 1e-6


def spacing_label(l0_mm: float) -> str:
    """The spacing as it appears in result paths (``l0_<label>``): mm, shortest form."""
    return f"{float(l0_mm):g}"


def run_overrides(case: dict[str, Any], method: str, l0_mm: float) -> list[str]:
    """Scene overrides (``key=value``) for one run of ``case`` with ``method`` at ``l0_mm``."""
    from solver.scene import load_scene

    base = list(case.get("set", [])) + [f"method={method}"]
    member = int(case.get("member", 0))
    if member:  # an ensemble member: the same scene with its fluid particles displaced
        base += [f"fluid.perturbation={ENSEMBLE_PERTURBATION:g}", f"fluid.seed={member}"]
    scene = load_scene(case["scene"], base)
    extra = []
    period = None
    if case.get("resonance"):
        depth = max(block["y1"] for block in scene["fluid"]["blocks"]) - min(
            block["y0"] for block in scene["fluid"]["blocks"]
        )
        period = theory.sloshing_natural_period(scene["tank"]["length"], depth)
        extra.append(f"motion.period={period:.6g}")
    elif scene["motion"]["kind"] == "sway":
        period = scene["motion"]["period"]
    if "periods" in case:
        if period is None:
            raise ValueError(f"case {case['scene']}: 'periods' needs a sway motion")
        end = float(case["periods"]) * float(f"{period:.6g}")
    else:
        end = float(case["end"])
    end = float(f"{end:.6g}")
    snapshots = case.get("snapshots", scene.get("snapshots", []))
    snapshots = [float(s) for s in snapshots if float(s) <= end]
    extra += [
        f"resolution.l0={float(l0_mm) / 1000.0:.6g}",
        f"time.end={end:.6g}",
        f"time.output_interval={float(case['output_interval']):.6g}",
        "snapshots=[" + ", ".join(f"{s:.6g}" for s in snapshots) + "]",
    ]
    return base + extra


def build_scene(case: dict[str, Any], method: str, l0_mm: float) -> dict[str, Any]:
    """The validated scene of one run (:func:`run_overrides` applied)."""
    from solver.scene import load_scene

    return load_scene(case["scene"], run_overrides(case, method, l0_mm))
