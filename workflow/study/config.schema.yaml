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
        # the registered methods (solver.methods.METHODS), checked by study.config_check
        items: {type: string}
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
      measured_case:
        type: string
        default: sloshing_T1.3
        description: >-
          The case (a key of `cases`) whose finest runs the Fig. 6 comparison with the measured
          trace draws; its runs cover 18 forcing periods so that they are scored over periods
          13-18 (solver.analysis.scoring).
      load_statistics:
        type: object
        additionalProperties: false
        default: {}
        description: >-
          The impact tables of every run and the load statistics (study.loads; issue 37):
          declustering, the case whose impacts are fitted, the fits and the return periods.
        properties:
          declustering_periods:
            type: number
            exclusiveMinimum: 0
            default: 0.25
            description: >-
              Wet spells of a probe closer than this many forcing periods (the peak period of
              an irregular motion) form one impact (the merge gap of
              solver.analysis.impacts.find_impacts); the regression metrics keep the rule of
              their baselines (study.metrics.impact_rule, a quarter period).
          case:
            type: string
            description: >-
              The `irregular` case (a key of `cases`) whose pooled impacts are fitted; default:
              the first case of kind `irregular`, none when there is no such case.
          families:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [weibull3, gev, gumbel, gpd, lognormal, normal]}
            default: [weibull3, gpd, lognormal]
            description: Families fitted to the peaks (solver.analysis.loads.FAMILIES).
          gpd_quantile:
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 1
            default: 0.7
            description: The GPD threshold, as a quantile of the pooled peaks.
          bootstrap:
            type: integer
            minimum: 20
            default: 200
            description: Bootstrap resamples of every fit (intervals and goodness of fit).
          confidence:
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 1
            default: 0.9
            description: Level of the intervals.
          return_periods_h:
            type: array
            minItems: 1
            items: {type: number, exclusiveMinimum: 0}
            default: [1, 3]
            description: Durations (hours, model scale) whose return levels are reported.
          full_scale_factor:
            type: number
            minimum: 1
            default: 50
            description: >-
              Geometric scale of the Froude-scaled illustration (time x sqrt(s), pressure x s;
              water at both scales). An illustration only: impact pressures do not scale by
              Froude (air, compressibility, the density ratio of the gas).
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
        required: [cases, baseline_realizations, k, floors, statistics]
        description: >-
          The statistical regression check (solver.analysis.statistics.compare_bands) against
          data/baselines/statistics.csv: a statistic moved when the median of the current
          members leaves the baseline ensemble median by more than max(k x spread, floor).
        properties:
          cases:
            type: object
            minProperties: 1
            description: >-
              Cases checked, name (a key of `cases`) -> the spacing (mm) checked; the baseline
              ensemble (`snakemake update_baselines`) runs them at that spacing.
            additionalProperties: {type: number, exclusiveMinimum: 0}
          baseline_realizations:
            type: integer
            minimum: 2
            description: >-
              Members of a baseline ensemble (seeds 1001, 1002, ...: none is a study member).
          k:
            type: number
            exclusiveMinimum: 0
            description: Band half-width in baseline spreads (robust standard deviations).
          floors:
            type: object
            additionalProperties: false
            required: [phase, pressure, impulse, time]
            description: >-
              Smallest band per statistic family: phase (periods) and time (s) absolute,
              pressure and impulse relative to the baseline median.
            properties:
              phase: {type: number, minimum: 0}
              pressure: {type: number, minimum: 0}
              impulse: {type: number, minimum: 0}
              time: {type: number, minimum: 0}
          statistics:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: string}
            description: Statistics compared (names of study.run_statistics).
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
        enum: [dambreak, lobovsky, sloshing, hydrostatic, rolling, irregular]
        description: >-
          Which metrics apply (study.case_metrics); `irregular`: a scene whose motion is
          irregular (solver.motion.irregular), whose members are realizations of its sea
          state (member k: motion.seed k, study.run_overrides).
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
      realizations:
        type: integer
        minimum: 1
        default: 1
        description: >-
          Ensemble members of every run of the case: member 0 the exact lattice, member k a
          start perturbation of 1e-6 l0 with seed k (study.run_overrides).
      member_spacings_mm:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0}
        description: >-
          The spacings at which members 1, 2, ... run (default all of `spacings_mm`): member 0
          runs at every spacing; an ensemble at the finest spacings may not fit the budget.
      snapshots:
        type: array
        items: {type: number, minimum: 0}
      animation_frames:
        type: integer
        minimum: 0
        default: 0
        description: >-
          Snapshots for the animation (reports/figures/<case>_animation.gif): this many more
          snapshot times evenly over the first forcing period after the ramp (sway motion), in
          the finest run of member 0 only (study.run_case), beside the scene's; 0 = none.
          Snapshots are recording keys: the run keeps its fingerprint and baseline.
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
