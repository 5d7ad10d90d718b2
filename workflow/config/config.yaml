# Study configuration, validated against workflow/config/config.schema.yaml (unknown keys are
# rejected). Pick a variant with `snakemake -j2 --config study=quick` (default: `default`).
# Spacings are in mm; a run writes results/<case>/<method>/l0_<mm>/.
#
# Budgets measured on the 2-core development machine (1 thread per job, `-j2`): see README.md.
# The sloshing cases run fewer forcing periods than the scenes' 18 (`default`: a 2-period ramp
# instead of the scenes' 3, then 2 analysed periods) and `default` stops at l0 = 4 mm: with 3
# ramp periods and 3.5 mm it took 36 min 21 s from scratch (measured), over the 30-minute
# budget; 18 periods at 2.5 mm take over an hour per run. `full` runs the scenes' 18 periods
# at 5, 2.5 and 1.25 mm.
study: default

variants:
  quick:
    description: >-
      CI smoke study (about 3 minutes): every rule and figure at coarse spacings and short
      times; the numbers are not converged.
    methods: [original, subflow]
    threads: 1
    cases:
      dambreak:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [14, 12, 10], end: 0.45,
         output_interval: 0.002}
      dambreak_lobovsky:
        {scene: dambreak_lobovsky, kind: lobovsky, probe: sensor1, spacings_mm: [30], end: 0.8,
         output_interval: 0.004}
      hydrostatic:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [30, 25, 20], end: 0.5,
         output_interval: 0.01}
      sloshing_T1.3:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [10], periods: 4,
         output_interval: 0.002}
      sloshing_T1.7:
        {scene: sloshing_T1.7, kind: sloshing, probe: P1_left, spacings_mm: [10], periods: 4,
         output_interval: 0.002}
    stability:
      courant:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [20], end: 0.3,
         output_interval: 0.01, sweep: {key: time.cfl, values: [0.05, 0.2, 0.8]}}
      long_rest:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [30], end: 3.0,
         output_interval: 0.02}
      double_amplitude:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [15], periods: 4,
         output_interval: 0.004, set: [motion.amplitude=0.12]}
      resonance:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [15], periods: 4,
         output_interval: 0.004, resonance: true}
      roof_slam:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [20], periods: 4,
         output_interval: 0.004, resonance: true,
         set: ["fluid.blocks=[{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.24}]"]}
    regression: {phase_tolerance: 0.03, pressure_tolerance: 0.25}

  default:
    description: >-
      The laptop study (under 30 minutes on 2 cores): three spacings per case, sloshing for
      4 forcing periods (a 2-period ramp + 2 analysed) at 6, 5 and 4 mm (2.5 mm is in `full`).
    methods: [original, subflow]
    threads: 1
    cases:
      dambreak:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [8, 6, 4], end: 1.0,
         output_interval: 0.001}
      dambreak_lobovsky:
        {scene: dambreak_lobovsky, kind: lobovsky, probe: sensor1, spacings_mm: [20, 14, 10],
         end: 1.5, output_interval: 0.002}
      hydrostatic:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [15, 10, 7.5],
         end: 1.0, output_interval: 0.01}
      sloshing_T1.3:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [6, 5, 4],
         periods: 4, output_interval: 0.002, set: [motion.ramp_periods=2]}
      sloshing_T1.7:
        {scene: sloshing_T1.7, kind: sloshing, probe: P1_left, spacings_mm: [6, 5, 4],
         periods: 4, output_interval: 0.002, set: [motion.ramp_periods=2]}
    stability:
      courant:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [10], end: 0.6,
         output_interval: 0.005, sweep: {key: time.cfl, values: [0.05, 0.1, 0.2, 0.4, 0.8]}}
      long_rest:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [20], end: 30.0,
         output_interval: 0.05}
      double_amplitude:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [10], periods: 6,
         output_interval: 0.002, set: [motion.amplitude=0.12]}
      resonance:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [10], periods: 6,
         output_interval: 0.002, resonance: true}
      roof_slam:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [15], periods: 6,
         output_interval: 0.002, resonance: true,
         set: ["fluid.blocks=[{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.24}]"]}
    regression: {phase_tolerance: 0.03, pressure_tolerance: 0.25}

  full:
    description: >-
      The paper-scale study (many hours; for a cluster): the scenes' 18 forcing periods at 5,
      2.5 and 1.25 mm, the dam break down to 2 mm.
    methods: [original, subflow]
    threads: 4
    benchmark: true
    cases:
      dambreak:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [8, 4, 2], end: 1.0,
         output_interval: 0.001}
      dambreak_lobovsky:
        {scene: dambreak_lobovsky, kind: lobovsky, probe: sensor1, spacings_mm: [20, 10, 5],
         end: 1.5, output_interval: 0.002}
      hydrostatic:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [15, 7.5, 3.75],
         end: 2.0, output_interval: 0.01}
      sloshing_T1.3:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [5, 2.5, 1.25],
         periods: 18, output_interval: 0.001}
      sloshing_T1.7:
        {scene: sloshing_T1.7, kind: sloshing, probe: P1_left, spacings_mm: [5, 2.5, 1.25],
         periods: 18, output_interval: 0.001}
    stability:
      courant:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [8], end: 1.0,
         output_interval: 0.005, sweep: {key: time.cfl, values: [0.05, 0.1, 0.2, 0.4, 0.8]}}
      long_rest:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [10], end: 60.0,
         output_interval: 0.05}
      double_amplitude:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [5], periods: 10,
         output_interval: 0.002, set: [motion.amplitude=0.12]}
      resonance:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [5], periods: 10,
         output_interval: 0.002, resonance: true}
      roof_slam:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [5], periods: 10,
         output_interval: 0.002, resonance: true,
         set: ["fluid.blocks=[{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.24}]"]}
    regression: {phase_tolerance: 0.03, pressure_tolerance: 0.25}
