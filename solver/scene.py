"""Scene configuration: schema, defaults, overrides, loading and semantic checks.

A scene is a YAML mapping (or a dict) validated against `SCENE_SCHEMA`; unknown keys are
rejected, defaults are filled in and every problem is reported as one `ConfigError` line.
Lengths are in m, times in s; keys documented "in l0" are multiples of the particle spacing.
"""

from __future__ import annotations

import copy
import json
import os
import re
from collections.abc import Iterable, Mapping
from importlib.resources import files
from pathlib import Path
from typing import Any

import yaml

from solver.schema import ConfigError, validate

__all__ = [
    "SCENES_DIR",
    "SCENE_SCHEMA",
    "ConfigError",
    "apply_overrides",
    "builtin_scenes",
    "load_scene",
    "scene_json",
    "validate_scene",
]

SCENES_DIR = Path(files("solver.data") / "scenes")
"""The built-in scenes (``data/scenes/``, package data of ``solver.data``)."""

WHAT = "scene"
MIN_PARTICLES_ACROSS = 4
_TOL = 1e-9

KO1996 = "Koshizuka & Oka (1996, Nucl. Sci. Eng. 123)"
MPS_BOOK = (
    "the Koshizuka-lab MPS sample code (Koshizuka, Shibata, Kondo, Matsunaga, "
    "'Moving Particle Semi-implicit Method', Academic Press 2018)"
)
NAME_PATTERN = "^[A-Za-z][A-Za-z0-9_]*$"


# --------------------------------------------------------------------------------------
# schema building blocks


def _number(description: str, *, nullable: bool = False, **rules: Any) -> dict:
    """Number property; `rules` are JSON-Schema keywords (`default`, `exclusiveMinimum`...)."""
    kind = ["number", "null"] if nullable else "number"
    return {"type": kind, "description": description} | rules


def _integer(description: str, **rules: Any) -> dict:
    return {"type": "integer", "description": description} | rules


def _boolean(description: str, default: bool) -> dict:
    return {"type": "boolean", "description": description, "default": default}


def _enum(description: str, values: list[str], default: str) -> dict:
    return {"type": "string", "enum": values, "description": description, "default": default}


def _object(description: str, properties: dict, required: Iterable[str] = (), **rules: Any) -> dict:
    """Closed mapping: only the listed keys are allowed."""
    schema = {
        "type": "object",
        "description": description,
        "properties": properties,
        "additionalProperties": False,
    }
    if required:
        schema["required"] = list(required)
    return schema | rules


def _named_mapping(description: str, value_schema: dict) -> dict:
    """Mapping from a user-chosen name (letter, then letters/digits/_) to `value_schema`."""
    return {
        "type": "object",
        "description": description,
        "propertyNames": {"type": "string", "pattern": NAME_PATTERN},
        "additionalProperties": value_schema,
        "default": {},
    }


def _point(description: str, *axes: str) -> dict:
    coords = {axis: _number(f"{axis} coordinate (m)") for axis in axes}
    return _object(description, coords, required=axes)


# Tank motion: one entry per kind, {parameter: schema}. A new kind (e.g. "sway" with
# amplitude, period, ramp_periods, or "table" with file) only needs an entry here; the
# parameters of the other kinds are rejected for it and its defaults are filled per kind.
MOTION_KINDS: dict[str, dict[str, dict]] = {
    "none": {},
    "sway": {
        "amplitude": _number("Sway amplitude (m).", exclusiveMinimum=0),
        "period": _number("Forcing period (s).", exclusiveMinimum=0),
        "ramp_periods": _number(
            "Periods over which the amplitude ramps up smoothly (quintic smoothstep); "
            "project default.",
            minimum=0,
            default=3.0,
        ),
    },
    "table": {
        "file": {
            "type": "string",
            "minLength": 1,
            "description": "CSV with header t,x (s, m); a relative path is taken from the "
            "scene file's folder.",
        },
    },
}
MOTION_REQUIRED: dict[str, list[str]] = {"sway": ["amplitude", "period"], "table": ["file"]}


def _motion_schema() -> dict:
    properties: dict[str, dict] = {
        "kind": _enum("Prescribed tank motion.", list(MOTION_KINDS), "none"),
    }
    branches = []
    for kind, parameters in MOTION_KINDS.items():
        properties.update(
            {key: {"description": sub.get("description", "")} for key, sub in parameters.items()}
        )
        if parameters or MOTION_REQUIRED.get(kind):
            then: dict[str, Any] = {"properties": parameters}
            if MOTION_REQUIRED.get(kind):
                then["required"] = MOTION_REQUIRED[kind]
            branches.append({"if": {"properties": {"kind": {"const": kind}}}, "then": then})
    schema = _object("Tank motion.", properties, default={})
    if branches:
        schema["allOf"] = branches
    return schema


SCENE_SCHEMA: dict[str, Any] = _object(
    "2D MPS sloshing scene.",
    {
        "name": {"type": "string", "description": "Scene name."},
        "description": {"type": "string", "description": "Free text."},
        "method": _enum(
            "Pressure method: original MPS or sub-flow pressure.",
            ["original", "subflow"],
            "original",
        ),
        "tank": _object(
            "Rectangular tank, lower-left inner corner at (0, 0).",
            {
                "length": _number("Inner length (m).", exclusiveMinimum=0),
                "height": _number("Inner height (m).", exclusiveMinimum=0),
                "wall_layers": _integer("Wall particle layers.", minimum=1, default=2),
                "dummy_layers": _integer(
                    "Dummy particle layers behind the wall.", minimum=0, default=2
                ),
                "roof": _boolean("Closed tank with a roof wall.", True),
                "wall_fit": _boolean(
                    "Space the wall and dummy particles evenly along each wall, length / "
                    "round(length / l0) apart, so that no wall has a slot at a corner where the "
                    "length or the height is not a multiple of l0; false: on the fluid lattice, "
                    "whose far corners then have a slot up to 2 l0 wide (docs/walls.md).",
                    True,
                ),
            },
            required=["length", "height"],
        ),
        "fluid": _object(
            "Initial fluid.",
            {
                "blocks": {
                    "type": "array",
                    "description": "Rectangular fluid blocks filled with particles.",
                    "minItems": 1,
                    "items": _object(
                        "Block [x0, x1] x [y0, y1] (m).",
                        {key: _number(f"{key} (m).") for key in ("x0", "y0", "x1", "y1")},
                        required=["x0", "y0", "x1", "y1"],
                    ),
                },
                "density": _number("Density (kg/m3).", exclusiveMinimum=0, default=1000.0),
                "viscosity": _number(
                    "Kinematic viscosity (m2/s); default: water.", minimum=0, default=1.0e-6
                ),
                "perturbation": _number(
                    "Random initial displacement of every fluid particle, uniform in [-a, a] "
                    "per coordinate, in l0 (0 = the exact lattice).  Gives independent "
                    "realizations of a chaotic run (ensembles); project choice.",
                    minimum=0,
                    maximum=0.1,
                    default=0.0,
                ),
                "seed": _integer(
                    "Seed of the random generator of fluid.perturbation.", minimum=0, default=0
                ),
            },
            required=["blocks"],
        ),
        "gravity": _number(
            "Gravitational acceleration, downwards (m/s2).", minimum=0, default=9.81
        ),
        "resolution": _object(
            "Particle resolution.",
            {"l0": _number("Initial particle spacing l0 (m).", exclusiveMinimum=0)},
            required=["l0"],
        ),
        "time": _object(
            "Time stepping.",
            {
                "end": _number("End time (s).", exclusiveMinimum=0),
                "output_interval": _number("Output interval (s).", exclusiveMinimum=0),
                "cfl": _number(
                    "Courant number for the time step; project default.",
                    exclusiveMinimum=0,
                    maximum=1,
                    default=0.2,
                ),
                "dt_max": _number(
                    "Largest time step (s); null = automatic.",
                    nullable=True,
                    exclusiveMinimum=0,
                    default=None,
                ),
                "dt_min": _number(
                    "Smallest time step (s); null = automatic.",
                    nullable=True,
                    exclusiveMinimum=0,
                    default=None,
                ),
            },
            required=["end", "output_interval"],
        ),
        "probes": _named_mapping(
            "Pressure probes: name -> point (m).", _point("Probe position (m).", "x", "y")
        ),
        "gauges": _named_mapping(
            "Free-surface elevation gauges: name -> x (m).", _point("Gauge position (m).", "x")
        ),
        "snapshots": {
            "type": "array",
            "description": "Times of particle snapshots (s).",
            "items": _number("Snapshot time (s).", minimum=0),
            "default": [],
        },
        "outputs": _object(
            "Optional outputs.",
            {
                "surge_front": _boolean("Record the surge-front position.", False),
                "wall_forces": _boolean(
                    "Record the horizontal force of the fluid on the two end walls (the "
                    "method's wall pressure integrated over each wall, per unit breadth), the "
                    "fluid's momentum and, for a moving tank, its acceleration: the wall "
                    "force balance of solver.analysis.forces.",
                    False,
                ),
            },
            default={},
        ),
        "motion": _motion_schema(),
        "mps": _object(
            "MPS model parameters.",
            {
                "re_number_density": _number(
                    f"Radius for number density (in l0); {KO1996}.",
                    exclusiveMinimum=0,
                    default=2.1,
                ),
                "re_gradient": _number(
                    f"Radius for the gradient (in l0); {KO1996}.",
                    exclusiveMinimum=0,
                    default=2.1,
                ),
                "re_laplacian": _number(
                    f"Radius for the Laplacian (in l0); {KO1996}.",
                    exclusiveMinimum=0,
                    default=4.0,
                ),
                "surface_beta": _number(
                    f"Free surface if n < beta * n0; {KO1996}.",
                    exclusiveMinimum=0,
                    exclusiveMaximum=1,
                    default=0.97,
                ),
                "relaxation": _number(
                    f"Relaxation of the pressure source term; {MPS_BOOK}.",
                    exclusiveMinimum=0,
                    maximum=1,
                    default=0.2,
                ),
                "compressibility": _number(
                    f"Artificial compressibility (1/Pa); {MPS_BOOK}.",
                    minimum=0,
                    default=0.45e-9,
                ),
                "gradient_normalisation": _enum(
                    f"Gradient denominator: n0 ({KO1996}) or local, the sum of weights "
                    "in Sueyoshi et al.'s eq. (1).",
                    ["n0", "local"],
                    "n0",
                ),
                "gradient_minimum_pressure": _boolean(
                    f"Replace phi_i in eq. (1) by the neighbourhood minimum pressure, so that "
                    f"every pair repels ({KO1996}); false uses phi_i as printed.",
                    True,
                ),
                "clip_negative_pressure": _boolean(
                    f"Set negative pressure to zero; {KO1996}, {MPS_BOOK}.", True
                ),
                "neighbour_skin": _number(
                    "Neighbour-list skin (in l0); project default.", minimum=0, default=0.5
                ),
            },
            default={},
        ),
        "subflow": _object(
            "The sub-flow field of the present method (method: subflow; eqs. 8-11).",
            {
                "node_velocity": _enum(
                    "Particle (node) velocity in the convection term of eq. (8): new = u^{n+1}, "
                    "the velocity with which the nodes travel over the step (eq. 7); old = u^n. "
                    "Project choice, see solver.subflow.",
                    ["new", "old"],
                    "new",
                ),
                "normalisation": _enum(
                    "Denominator of the divergence eq. (9) and the gradient of eq. (11): n0, as "
                    "in the Laplacian of eq. (10), or local, the sum of weights printed in "
                    "eqs. (1) and (9). Chosen by measurement, see solver.subflow.",
                    ["n0", "local"],
                    "n0",
                ),
                "gradient_minimum_pressure": _boolean(
                    "Use the neighbourhood minimum pressure as the reference of eq. (1) in "
                    "eq. (11), as the MPS step does; false uses P_i as printed (needed by the "
                    "corrected operators, which are exact only with P_i). Chosen by measurement, "
                    "see solver.subflow.",
                    False,
                ),
                "operators": _enum(
                    "Divergence of eq. (9) and pressure gradient of eq. (11): mps = as printed "
                    "(eqs. 9 and 1); corrected = the same sums with the moment-matrix correction, "
                    "exact for linear fields on any arrangement. Chosen by measurement, see "
                    "solver.subflow.",
                    ["mps", "corrected"],
                    "corrected",
                ),
                "convection": _boolean(
                    "Keep the ALE convection term -((u_ALE - u) . grad) u_ALE of eq. (8).", True
                ),
                "surface_velocity": _enum(
                    "u_ALE on the free-surface band after each step: extrapolate = weighted mean "
                    "of u_ALE over the neighbours inside the fluid (the particle velocity where "
                    "there are none); particle = the particle velocity (nodes on the surface are "
                    "material); free = left to eqs. (8)-(11). Chosen by measurement, see "
                    "solver.subflow.",
                    ["extrapolate", "particle", "free"],
                    "extrapolate",
                ),
                "surface_set": _enum(
                    "Dirichlet particles (P_ALE = 0) of eq. (10): mps = those of eq. (6); "
                    "open = those of them with no neighbour within re_gradient inside the cone "
                    "of half-angle surface_cone around the direction where their neighbourhood "
                    "is thinnest, so that holes in the jittering interior are not pressure "
                    "sinks. Chosen by measurement, see solver.subflow.",
                    ["open", "mps"],
                    "open",
                ),
                "hole_density": _number(
                    "surface_set: open takes back only particles with n* at least this times "
                    "n0 (a hole in the bulk is nearly full; spray is not). Project choice.",
                    exclusiveMinimum=0,
                    maximum=1,
                    default=0.9,
                ),
                "surface_cone": _number(
                    "Half-angle (degrees) of the cone of surface_set: open. Project choice.",
                    exclusiveMinimum=0,
                    exclusiveMaximum=90,
                    default=45.0,
                ),
                "surface_asymmetry": _number(
                    "A fluid particle whose neighbourhood asymmetry |sum w e_ij| / sum w exceeds "
                    "this counts as on the surface for surface_velocity (0 = full neighbourhood, "
                    "about 0.4 at a flat surface). Chosen by measurement, see solver.subflow.",
                    minimum=0,
                    maximum=1,
                    default=0.1,
                ),
                "reset_deviation": _number(
                    "Set u_ALE = u on a runaway particle (reset_criterion), with this times "
                    "the reference speed sqrt(2 g H) as the limit (0 = never). Chosen by "
                    "measurement, see solver.subflow.",
                    minimum=0,
                    default=1.0,
                ),
                "reset_criterion": _enum(
                    "Runaway particle: speed = |u_ALE| exceeds |u| by more than the limit (a "
                    "sub-flow stopped at a wall is not reset); deviation = |u_ALE - u| exceeds "
                    "the limit. Chosen by measurement, see solver.subflow.",
                    ["speed", "deviation"],
                    "speed",
                ),
                "resync_interval": _integer(
                    "Set u_ALE = u every this many steps; 0 = never (the paper mentions no "
                    "re-synchronisation). Project default.",
                    minimum=0,
                    default=0,
                ),
                "relaxation_time": _number(
                    "Time scale tau (s) over which u_ALE is tied to the particle velocity: "
                    "before eq. (8) of every step, u_ALE += min(dt / tau, 1) (u^n - u_ALE); "
                    "0 = off, as in the paper. Without it the sub-flow drifts from the particle "
                    "flow and P_ALE carries less than the wall load (docs/measured.md). "
                    "Project addition; the default is the paper's until one is chosen by "
                    "measurement.",
                    minimum=0,
                    default=0.0,
                ),
                "relaxation": _enum(
                    "What relaxation_time relaxes: velocity = every fluid particle's u_ALE "
                    "towards its u; momentum = only the mean of u_ALE over the fluid towards the "
                    "mean of u (a uniform correction: the sub-flow's momentum); smoothed = "
                    "each u_ALE towards the kernel mean of u over its neighbours. Project "
                    "addition (docs/measured.md).",
                    ["velocity", "momentum", "smoothed"],
                    "velocity",
                ),
                "tolerance": _number(
                    "Relative residual tolerance of the eq. (10) solve; null = "
                    "pressure_solver.tolerance. The sub-flow never moves a particle, so its "
                    "solve error does not grow through the particle chaos that makes the MPS "
                    "tolerance a bit-for-bit question: the 4 mm dam break to 0.6 s at 1e-4 "
                    "instead of 1e-8 leaves every particle and the MPS pressure bit for bit "
                    "the same and changes P_ALE at P1 by at most 0.0046 % of its peak (1e-3: "
                    "0.041 %, 1e-2: 0.64 %), with 6.9 instead of 15.1 iterations per step "
                    "(incompressible; with sound_speed 10 m/s: 0.019 %, 1e-3: 2.8 %). Chosen by "
                    "measurement.",
                    nullable=True,
                    exclusiveMinimum=0,
                    exclusiveMaximum=1,
                    default=1.0e-4,
                ),
                "sound_speed": _number(
                    "Sound speed c of the sub-flow (m/s); 0 = incompressible (eq. 10 with the "
                    "compressibility term of eq. 6). With c > 0, eq. (10) gets the term "
                    "(P^{n+1} - P^n) / (c dt)^2 of the continuity equation with kappa = "
                    "1 / (rho c^2), so that fluid arriving at a wall is stopped over the time "
                    "sound takes to cross the impact region instead of within one time step. "
                    "The default is about 3 times the fastest flow of the built-in scenes (2.3 "
                    "to 3.8 m/s); scale it with the impact speed. Project addition, chosen by "
                    "measurement, see solver.subflow.",
                    minimum=0,
                    default=10.0,
                ),
                "clip_negative_pressure": _boolean(
                    "Set negative P_ALE to zero (the sub-flow moves no particle, so it needs no "
                    "such stabilisation). Project default.",
                    False,
                ),
            },
            default={},
        ),
        "collision": _object(
            "Particle collision model.",
            {
                "enabled": _boolean(f"Apply the collision model; {MPS_BOOK}.", True),
                "distance": _number(
                    f"Collision distance (in l0); {KO1996}, {MPS_BOOK}.",
                    exclusiveMinimum=0,
                    exclusiveMaximum=1,
                    default=0.5,
                ),
                "restitution": _number(
                    f"Coefficient of restitution; {KO1996}, {MPS_BOOK}.",
                    minimum=0,
                    maximum=1,
                    default=0.2,
                ),
            },
            default={},
        ),
        "walls": _object(
            "Wall surface condition (solver.walls).",
            {
                "surface_condition": _enum(
                    "no_penetration: a fluid particle beyond the wall surface after a step is "
                    "put back on it without outward normal velocity (u.n = 0); none: only the "
                    "wall particles' pressure and the collision model hold the fluid "
                    "(docs/walls.md).",
                    ["no_penetration", "none"],
                    "no_penetration",
                ),
            },
            default={},
        ),
        "pressure_solver": _object(
            "Pressure Poisson solver.",
            {
                "method": _enum(
                    "Linear solver (see solver.pressure.SOLVERS); chosen by measurement "
                    "(python -m solver bench --solvers). deflated_cg: Jacobi-PCG deflated by "
                    "an aggregation coarse space (Saad, Yeung, Erhel & Guyomarc'h 2000), about "
                    "10x fewer iterations than jacobi_cg at l0 = 2 mm and 3-4x less time per "
                    "step; jacobi_cg: Jacobi-preconditioned CG; sgs_cg: CG with a symmetric "
                    "Gauss-Seidel preconditioner; amg_cg: CG with a pyamg smoothed-aggregation "
                    "V-cycle; direct: SuperLU sparse factorisation.",
                    ["deflated_cg", "jacobi_cg", "sgs_cg", "amg_cg", "direct"],
                    "deflated_cg",
                ),
                "tolerance": _number(
                    "Relative residual tolerance, checked against its effect on P1 (python -m "
                    "solver bench --solvers): re-solving every step of the 4 mm dam-break "
                    "impact at 1e-8 instead of 1e-10 changes P1 by under 0.0001 % of its peak "
                    "(1e-4: 0.013 %, 1e-3: 0.09 %, 1e-2: 1.5 %; the criterion is 0.5 %). "
                    "1e-4 would halve the iterations (still water: 15.3 -> 7.0 per step) but is "
                    "not the default: the peak-timing baselines reproduce only bit for bit, and "
                    "1e-4 moves a quick-study peak beyond its tolerance, as 2 threads instead "
                    "of 1 or a 1e-6 l0 start perturbation do (see README, Performance).",
                    exclusiveMinimum=0,
                    exclusiveMaximum=1,
                    default=1.0e-8,
                ),
                "max_iterations": _integer(
                    "Iteration limit; project default.", minimum=1, default=5000
                ),
            },
            default={},
        ),
        "diagnostics": _object(
            "Post-processing parameters.",
            {
                "probe_radius": _number(
                    "Pressure probe averaging radius (in l0); project default.",
                    exclusiveMinimum=0,
                    default=2.1,
                ),
                "gauge_halfwidth": _number(
                    "Half-width of the gauge column (in l0); project default.",
                    exclusiveMinimum=0,
                    default=1.0,
                ),
                "gap": _number(
                    "A gap larger than this (in l0) separates a detached droplet from the "
                    "connected fluid; project default.",
                    exclusiveMinimum=0,
                    default=2.0,
                ),
            },
            default={},
        ),
        "guards": _object(
            "Run-time safety limits.",
            {
                "max_speed": _number(
                    "Abort above this particle speed (m/s); null = automatic.",
                    nullable=True,
                    exclusiveMinimum=0,
                    default=None,
                ),
                "left_tank": _enum(
                    "A fluid particle beyond the outer edge of the wall layers: stop the run "
                    "(status unstable), or remove it from the run and go on (counted per "
                    "sample in removed_particles, with a warning).",
                    ["stop", "remove"],
                    "stop",
                ),
            },
            default={},
        ),
    },
    required=["name", "tank", "fluid", "resolution", "time"],
)
SCENE_SCHEMA["$schema"] = "https://json-schema.org/draft/2020-12/schema"


# --------------------------------------------------------------------------------------
# semantic checks


def _fail(path: str, value: Any, allowed: str) -> ConfigError:
    return ConfigError.at(WHAT, path, value, allowed)


def _check_semantics(scene: dict) -> None:
    length, height = scene["tank"]["length"], scene["tank"]["height"]
    l0 = scene["resolution"]["l0"]
    time = scene["time"]

    if scene["motion"]["kind"] == "table":
        from solver.motion import read_table

        try:
            read_table(scene["motion"]["file"])
        except (OSError, ValueError) as exc:
            reason = str(exc).split(": ", 1)[-1].splitlines()[0]
            raise _fail("motion.file", scene["motion"]["file"], reason) from None

    if l0 > length / MIN_PARTICLES_ACROSS or l0 > height / MIN_PARTICLES_ACROSS:
        limit = min(length, height) / MIN_PARTICLES_ACROSS
        raise _fail(
            "resolution.l0",
            l0,
            f"must be <= {limit:g} m (a quarter of the tank length and height)",
        )

    tank = {"x": (length, "tank.length"), "y": (height, "tank.height")}
    for i, block in enumerate(scene["fluid"]["blocks"]):
        where = f"fluid.blocks.{i}"
        for axis, (size, size_key) in tank.items():
            lo, hi = block[f"{axis}0"], block[f"{axis}1"]
            if not hi > lo:
                raise _fail(f"{where}.{axis}1", hi, f"must be > {axis}0 = {lo!r}")
            for key, value in ((f"{axis}0", lo), (f"{axis}1", hi)):
                if not 0 <= value <= size:
                    raise _fail(
                        f"{where}.{key}",
                        value,
                        f"must lie inside the tank, 0 <= {axis} <= {size!r} ({size_key})",
                    )
            if (hi - lo) / l0 < MIN_PARTICLES_ACROSS - _TOL:
                raise _fail(
                    f"{where}.{axis}1",
                    hi,
                    f"block must be at least {MIN_PARTICLES_ACROSS} particles across in "
                    f"{axis}: {axis}1 - {axis}0 >= {MIN_PARTICLES_ACROSS * l0:g} m "
                    f"({MIN_PARTICLES_ACROSS} * resolution.l0)",
                )

    for name, probe in scene["probes"].items():
        for axis, (size, size_key) in tank.items():
            if not 0 <= probe[axis] <= size:
                raise _fail(
                    f"probes.{name}.{axis}",
                    probe[axis],
                    f"must lie inside the tank, 0 <= {axis} <= {size!r} ({size_key})",
                )
    for name, gauge in scene["gauges"].items():
        if not 0 <= gauge["x"] <= length:
            raise _fail(
                f"gauges.{name}.x",
                gauge["x"],
                f"must lie inside the tank, 0 <= x <= {length!r} (tank.length)",
            )

    end = time["end"]
    for i, t in enumerate(scene["snapshots"]):
        if not t <= end:
            raise _fail(f"snapshots.{i}", t, f"must be within [0, {end!r}] (time.end)")
    if not time["output_interval"] <= end:
        raise _fail(
            "time.output_interval", time["output_interval"], f"must be <= {end!r} (time.end)"
        )
    dt_min, dt_max = time["dt_min"], time["dt_max"]
    if dt_min is not None and dt_max is not None and dt_min > dt_max:
        raise _fail("time.dt_min", dt_min, f"must be <= {dt_max!r} (time.dt_max)")

    motion = scene["motion"]
    own = MOTION_KINDS[motion["kind"]]
    for key in motion:
        if key != "kind" and key not in own:
            raise _fail(
                f"motion.{key}", motion[key], f"not a parameter of motion kind {motion['kind']!r}"
            )


def validate_scene(config: Mapping[str, Any]) -> dict:
    """Validate a scene mapping (schema + semantic checks); return the resolved copy."""
    scene = validate(config, SCENE_SCHEMA, what=WHAT)
    _check_semantics(scene)
    return scene


# --------------------------------------------------------------------------------------
# YAML, overrides, loading


class _Loader(yaml.SafeLoader):
    """Safe YAML loader that also reads `1e-3` as a float (YAML 1.2) and rejects
    duplicate keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, str | int | float | bool) or key is None:
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r}", key_node.start_mark
                    )
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _yaml_load(text: str) -> Any:
    return yaml.load(text, Loader=_Loader)  # _Loader is a SafeLoader subclass


def _yaml_problem(exc: yaml.YAMLError) -> str:
    problem = getattr(exc, "problem", None) or getattr(exc, "context", None) or str(exc)
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    if mark is not None:
        problem = f"{problem} (line {mark.line + 1}, column {mark.column + 1})"
    return problem


def builtin_scenes() -> list[str]:
    """Names of the built-in scenes (stems of data/scenes/*.yaml), sorted."""
    return sorted(path.stem for path in SCENES_DIR.glob("*.yaml"))


def apply_overrides(config: Mapping[str, Any], overrides: Iterable[str]) -> dict:
    """Return a copy of `config` with `dotted.key=value` overrides applied.

    Values are read as YAML (`0.004` -> float, `subflow` -> str, `[1, 2]` -> list);
    missing intermediate mappings are created and integer segments index lists.
    """
    result = copy.deepcopy(dict(config))
    for override in overrides:
        text = str(override)
        key, sep, raw = text.partition("=")
        parts = key.strip().split(".")
        if not sep or not all(part.strip() for part in parts):
            raise ConfigError(
                f"{WHAT}: override {text!r} is not allowed: must have the form dotted.key=value"
            )
        parts = [part.strip() for part in parts]
        try:
            value = _yaml_load(raw)
        except yaml.YAMLError as exc:
            raise ConfigError(
                f"{WHAT}: override {text!r} is not allowed: value is not valid YAML: "
                f"{_yaml_problem(exc)}"
            ) from None
        node: Any = result
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[: depth + 1])
            if isinstance(node, dict):
                if last:
                    node[part] = value
                else:
                    node = node.setdefault(part, {})
            elif isinstance(node, list):
                if not (part.isdecimal() and int(part) < len(node)):
                    raise ConfigError(
                        f"{WHAT}: override {text!r} is not allowed: {where} is not an index "
                        f"of a list with {_items(len(node))}"
                    )
                if last:
                    node[int(part)] = value
                else:
                    node = node[int(part)]
            else:
                parent = ".".join(parts[:depth])
                raise ConfigError(
                    f"{WHAT}: override {text!r} is not allowed: {parent} = {node!r} is not a "
                    "mapping or list"
                )
    return result


def _items(count: int) -> str:
    return f"{count} item" if count == 1 else f"{count} items"


def _read_source(source: Any) -> dict:
    if isinstance(source, Mapping):
        return copy.deepcopy(dict(source))
    if not isinstance(source, str | os.PathLike):
        raise ConfigError(
            f"{WHAT}: source {source!r} is not allowed: must be a mapping, a YAML file "
            "or a built-in scene name"
        )
    path = Path(source)
    if not path.is_file():
        text = os.fspath(source)
        builtin = SCENES_DIR / f"{text}.yaml"
        if isinstance(source, str) and re.fullmatch(r"[\w.-]+", text) and builtin.is_file():
            path = builtin
        else:
            names = ", ".join(builtin_scenes()) or "none"
            raise ConfigError(
                f"{WHAT}: {text!r} is not allowed: no such file or built-in scene; "
                f"built-in scenes: {names}"
            )
    try:
        data = _yaml_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError(f"{WHAT}: {path}: invalid YAML: {_yaml_problem(exc)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{WHAT}: {path}: cannot be read: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(
            f"{WHAT}: {path}: top level = {type(data).__name__} is not allowed: must be a mapping"
        )
    motion = data.get("motion")
    if isinstance(motion, dict) and isinstance(motion.get("file"), str):
        # a motion table is found next to the scene file that names it
        motion["file"] = os.fspath((path.parent / motion["file"]).resolve())
    return data


def load_scene(source: Any, overrides: Iterable[str] = ()) -> dict:
    """Load, override and validate a scene; return the fully resolved new dict.

    `source` is a mapping, a path to a YAML file or a built-in scene name.
    """
    config = _read_source(source)
    config = apply_overrides(config, overrides)
    return validate_scene(config)


def scene_json(scene: Mapping[str, Any]) -> str:
    """Canonical JSON (sorted keys, compact) of a resolved scene."""
    try:
        return json.dumps(scene, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{WHAT}: cannot be written as JSON: {exc}") from None
