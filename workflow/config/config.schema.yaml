$schema: "https://json-schema.org/draft/2020-12/schema"
description: Study configuration of the sloshing-MPS workflow (unknown keys are rejected).
type: object
additionalProperties: false
required: [study, variants]
properties:
  study:
    type: string
    description: Name of the variant to run (a key of `variants`).
  variants:
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/variant"}
  checkpoint_interval:
    type: number
    minimum: 0
    default: 60
    description: >-
      Wall-clock seconds between the checkpoints a solver job writes beside its outputs
      (run.nc.checkpoint); a job killed and rerun resumes from the last one. 0 = no checkpoints.
$defs:
  variant:
    type: object
    additionalProperties: false
    required: [description, methods, threads, cases, stability, regression]
    properties:
      description: {type: string}
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [original, subflow]}
      threads:
        type: integer
        minimum: 1
        description: numba threads per solver job.
      benchmark:
        type: boolean
        default: false
        description: >-
          Run `python -m solver bench --quick` and `bench --solvers` (results/bench/) and put
          their tables in the report's performance section.
      cases:
        type: object
        minProperties: 1
        description: Convergence cases, name -> run specification.
        propertyNames: {pattern: "^[A-Za-z0-9_.]+$"}
        additionalProperties: {$ref: "#/$defs/case"}
      stability:
        type: object
        description: Stability runs, test name -> run specification (at a cheap spacing).
        propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
        additionalProperties: {$ref: "#/$defs/case"}
      regression:
        type: object
        additionalProperties: false
        required: [phase_tolerance, pressure_tolerance]
        properties:
          phase_tolerance:
            type: number
            exclusiveMinimum: 0
            maximum: 0.5
            description: Largest accepted change of a peak phase (fraction of a period).
          pressure_tolerance:
            type: number
            exclusiveMinimum: 0
            description: Largest accepted relative change of a peak magnitude.
  case:
    type: object
    additionalProperties: false
    required: [scene, kind, probe, spacings_mm, output_interval]
    oneOf:
      - required: [end]
      - required: [periods]
    properties:
      scene: {type: string, description: Built-in scene name or YAML path.}
      kind:
        enum: [dambreak, lobovsky, sloshing, hydrostatic]
        description: Which metrics apply (solver.analysis.study.case_metrics).
      probe: {type: string, description: Probe whose pressure is analysed.}
      spacings_mm:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0}
      end: {type: number, exclusiveMinimum: 0, description: Simulated time (s).}
      periods: {type: number, exclusiveMinimum: 0, description: Forcing periods simulated.}
      output_interval: {type: number, exclusiveMinimum: 0, description: Sampling interval (s).}
      resonance:
        type: boolean
        description: Force at the linear natural period T_1 of the tank and fill.
      snapshots:
        type: array
        items: {type: number, minimum: 0}
      set:
        type: array
        items: {type: string, pattern: "^[A-Za-z0-9_.]+=.*$"}
        description: Extra scene overrides key.sub=value.
      sweep:
        type: object
        additionalProperties: false
        required: [key, values]
        description: One run per value of a scene key (the test name gets _<value>).
        properties:
          key: {type: string}
          values:
            type: array
            minItems: 1
            items: {type: number}
