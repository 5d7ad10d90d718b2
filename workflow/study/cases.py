"""Run set-up of the study: one (case, method, spacing) of the study configuration as a scene.

A *case* of the study configuration (``workflow/config/config.yaml``) names a built-in scene
and how to run it: ``scene``, ``kind`` (which metrics apply: ``dambreak``, ``lobovsky``,
``sloshing``, ``hydrostatic``, ``rolling``), ``end`` (s) or ``periods`` (forcing periods, sloshing),
``output_interval`` (s), ``probe``, optional ``resonance`` (force at the linear natural period
T_1 of the tank and fill, :func:`solver.analysis.theory.sloshing_natural_period`), optional
``snapshots`` (else the scene's, dropped past the end), optional ``animation_frames`` (that
many more snapshots evenly over the first forcing period after the ramp, for the animation;
the finest run of member 0 only, :func:`run_case`), and ``set`` (extra ``key=value`` scene
overrides). :func:`run_case` is the case of one run, :func:`run_overrides` turns it, a method
and a spacing into the scene overrides; :func:`build_scene` loads the scene;
:func:`spacing_label` names the spacing in result paths.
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


#: case keys that say which runs a case has, not how one run goes: left out of a run's case
#: (:func:`run_case`, the job's params) so that adding a spacing or a member does not rerun the
#: runs that exist
NOT_A_RUN_KEY = ("spacings_mm", "realizations", "member_spacings_mm")

#: motion kinds drawn from a spectrum with a seed (solver.motion.irregular): an ensemble member
#: k of such a scene is another realization of its sea state (motion.seed + k), not a start
#: perturbation
IRREGULAR_MOTIONS = ("irregular", "irregular_roll")


def run_case(spec: dict[str, Any], l0_mm: float) -> dict[str, Any]:
    """The case of one run of ``spec`` (a study case or one of its members) at ``l0_mm``: the
    spec without :data:`NOT_A_RUN_KEY`, and with ``animation_frames`` only for member 0 at the
    finest of ``spacings_mm`` (the run the animation draws; the others keep the scene's
    snapshots). Snapshots are recording keys (``solver.analysis.statistics.RECORDING_KEYS``):
    the frames leave the run's fingerprint, its ensemble and its baseline as they are."""
    case = {
        key: value
        for key, value in spec.items()
        if key not in NOT_A_RUN_KEY and key != "animation_frames"
    }
    frames = int(spec.get("animation_frames", 0))
    finest = spacing_label(min(float(s) for s in spec["spacings_mm"]))
    if frames and not int(spec.get("member", 0)) and spacing_label(l0_mm) == finest:
        case["animation_frames"] = frames
    return case


def animation_times(start: float, period: float, frames: int) -> list[float]:
    """``frames`` snapshot times evenly over one period from ``start``: ``start + k T / frames``
    (k = 0 .. frames - 1, 6 significant digits as the overrides write them)."""
    return [float(f"{start + k * period / frames:.6g}") for k in range(int(frames))]


def run_overrides(case: dict[str, Any], method: str, l0_mm: float) -> list[str]:
    """Scene overrides (``key=value``) for one run of ``case`` with ``method`` at ``l0_mm``."""
    from solver.scene import load_scene

    base = list(case.get("set", [])) + [f"method={method}"]
    member = int(case.get("member", 0))
    # a member's overrides change neither the tank, the fill, the period nor the snapshots
    # that the rest reads from the scene
    scene = load_scene(case["scene"], base)
    if member and scene["motion"]["kind"] in IRREGULAR_MOTIONS:
        # a realization of the sea state: the scene's seed plus the member's index
        base += [f"motion.seed={int(scene['motion']['seed']) + member}"]
    elif member:  # an ensemble member: the same scene with its fluid particles displaced
        base += [f"fluid.perturbation={ENSEMBLE_PERTURBATION:g}", f"fluid.seed={member}"]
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
    snapshots = [
        float(f"{float(s):.6g}") for s in case.get("snapshots", scene.get("snapshots", []))
    ]
    if case.get("animation_frames"):  # the animation's frames, with the snapshots asked for
        if period is None:
            raise ValueError(f"case {case['scene']}: 'animation_frames' needs a sway motion")
        period = float(f"{period:.6g}")  # as motion.period and time.end have it
        start = float(scene["motion"]["ramp_periods"]) * period
        frames = animation_times(start, period, int(case["animation_frames"]))
        snapshots = sorted(set(snapshots) | set(frames))
    snapshots = [s for s in snapshots if s <= end]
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
