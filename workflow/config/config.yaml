# Study configuration, validated against workflow/study/config.schema.yaml (unknown keys are
# rejected). Pick a variant with `snakemake -j2 --config study=quick` (default: `default`).
# Spacings are in mm; a run writes results/<case>/<method>/l0_<mm>/.
#
# Budgets measured on the 2-core development machine (1 thread per job, `-j2`): docs/study.md.
# The sloshing cases run 12 forcing periods (the scenes' 3-period ramp, then 9 analysed), not
# the scenes' 18, and `default` stops at l0 = 10 mm, so that the study fits 30 minutes; `full`
# runs the scenes' 18 periods at 5, 2.5 and 1.25 mm. `realizations: N` runs N ensemble members
# per run (member 0 the exact lattice, member k a 1e-6 l0 start perturbation with seed k);
# `member_spacings_mm` limits the members 1.. to some spacings; `animation_frames: N` gives the
# finest run of member 0 N more snapshots over the first period after the ramp (the animation
# reports/figures/<case>_animation.gif). The statistical regression
# (`regression`) compares the regression cases with data/baselines/statistics.csv: the quick
# and default variants share the 10 mm sloshing runs, so one baseline ensemble serves both.
study: default

variants:
  quick:
    description: >-
      CI smoke study (about 3 minutes): every rule and figure at coarse spacings and short
      times; the numbers are not converged.
    methods: [original, subflow, stabilised]
    threads: 1
    cases:
      dambreak:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [14, 12, 10], end: 0.45,
         output_interval: 0.002, realizations: 4, member_spacings_mm: [10]}
      dambreak_lobovsky:
        {scene: dambreak_lobovsky, kind: lobovsky, probe: sensor1, spacings_mm: [30], end: 0.8,
         output_interval: 0.004}
      hydrostatic:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [30, 25, 20], end: 0.5,
         output_interval: 0.01}
      sloshing_T1.3:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [10], periods: 12,
         output_interval: 0.002, animation_frames: 40}
      sloshing_T1.7:
        {scene: sloshing_T1.7, kind: sloshing, probe: P1_left, spacings_mm: [10], periods: 12,
         output_interval: 0.002}
      sloshing_T1.3_measured:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [15], periods: 18,
         output_interval: 0.001}
      # SPHERIC test 10, lateral impact (measured: 102 repetitions): the first four impacts at S1,
      # to t = 8 s
      spheric10:
        {scene: spheric10_lateral_water, kind: rolling, probe: S1, spacings_mm: [15], end: 8.0,
         output_interval: 5.0e-5}
      # the Hu tank under irregular sway (JONSWAP, Tp = 1.3 s): the load statistics
      sloshing_irregular:
        {scene: sloshing_irregular, kind: irregular, probe: P1_left, spacings_mm: [15],
         end: 30.0, output_interval: 0.001, realizations: 2}
    measured_case: sloshing_T1.3_measured
    load_statistics: {bootstrap: 50}
    stability:
      courant:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [20], end: 0.3,
         output_interval: 0.01, sweep: {key: time.cfl, values: [0.2, 0.8]}}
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
    regression:
      # the statistical regression check (README, "The study"); k and the floors: see
      # data/baselines/README.md for the measurements behind them
      cases: {sloshing_T1.3: 10, sloshing_T1.7: 10, dambreak: 10}
      baseline_realizations: 8
      k: 4
      floors: {phase: 0.02, pressure: 0.05, impulse: 0.02, time: 0.005}
      statistics: [primary_phase_median, primary_pressure_median, secondary_pressure_median,
                   impulse_mean, impact_time, impact_pressure, impact_impulse]

  default:
    description: >-
      The laptop study (under 30 minutes on 2 cores): three spacings per case, sloshing for
      12 forcing periods (a 3-period ramp + 9 analysed) at 14, 12 and 10 mm with a second
      ensemble member at 14 mm (5, 2.5 and 1.25 mm are in `full`).
    methods: [original, subflow, stabilised]
    threads: 1
    cases:
      dambreak:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [10, 7, 5], end: 1.0,
         output_interval: 0.001}
      dambreak_lobovsky:
        {scene: dambreak_lobovsky, kind: lobovsky, probe: sensor1, spacings_mm: [30, 20, 14],
         end: 1.5, output_interval: 0.002}
      hydrostatic:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [20, 15, 10],
         end: 1.0, output_interval: 0.01}
      sloshing_T1.3:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [14, 12, 10],
         periods: 12, output_interval: 0.002, realizations: 2, member_spacings_mm: [14],
         animation_frames: 40}
      sloshing_T1.7:
        {scene: sloshing_T1.7, kind: sloshing, probe: P1_left, spacings_mm: [14, 12, 10],
         periods: 12, output_interval: 0.002, realizations: 2, member_spacings_mm: [14]}
      # the comparison with the measured trace (Fig. 6): the scenes' 18 periods, scored over
      # periods 13-18, at the finest spacing that fits the budget, sampled as the scene is
      # (1 ms: the score of a spiky pressure depends a little on it, docs/measured.md)
      sloshing_T1.3_measured:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [6], periods: 18,
         output_interval: 0.001}
      # SPHERIC test 10, lateral impact (measured: 102 repetitions): the first four impacts at S1,
      # to t = 8 s, at
      # one spacing with a second member (the budget), every method; 4, 3, 2 mm are in `full`
      spheric10:
        {scene: spheric10_lateral_water, kind: rolling, probe: S1, spacings_mm: [10], end: 8.0,
         output_interval: 5.0e-5, realizations: 2}
      # the Hu tank under irregular sway (JONSWAP, Tp = 1.3 s, significant double amplitude
      # 0.12 m): 4 realizations of 75 s after a 5 s ramp, both walls' P1 pooled, a few hundred
      # impacts for the load statistics (study.loads, docs/loads.md)
      sloshing_irregular:
        {scene: sloshing_irregular, kind: irregular, probe: P1_left, spacings_mm: [14],
         end: 80.0, output_interval: 0.001, realizations: 4}
    measured_case: sloshing_T1.3_measured
    # the impact tables of every run and the fits to the irregular case's impacts (defaults:
    # the schema's load_statistics)
    load_statistics: {declustering_periods: 0.25, full_scale_factor: 50}
    stability:
      courant:
        {scene: dambreak, kind: dambreak, probe: P1, spacings_mm: [10], end: 0.6,
         output_interval: 0.005, sweep: {key: time.cfl, values: [0.05, 0.1, 0.2, 0.4, 0.8]}}
      long_rest:
        {scene: hydrostatic, kind: hydrostatic, probe: d250, spacings_mm: [30], end: 30.0,
         output_interval: 0.05}
      double_amplitude:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [15], periods: 6,
         output_interval: 0.002, set: [motion.amplitude=0.12]}
      resonance:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [15], periods: 6,
         output_interval: 0.002, resonance: true}
      roof_slam:
        {scene: sloshing_T1.3, kind: sloshing, probe: P1_left, spacings_mm: [20], periods: 6,
         output_interval: 0.002, resonance: true,
         set: ["fluid.blocks=[{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.24}]"]}
    regression:
      # the statistical regression check (README, "The study"); k and the floors: see
      # data/baselines/README.md for the measurements behind them
      cases: {sloshing_T1.3: 10, sloshing_T1.7: 10}
      baseline_realizations: 8
      k: 4
      floors: {phase: 0.02, pressure: 0.05, impulse: 0.02, time: 0.005}
      statistics: [primary_phase_median, primary_pressure_median, secondary_pressure_median,
                   impulse_mean, impact_time, impact_pressure, impact_impulse]

  full:
    description: >-
      The paper-scale study (many hours; for a cluster): the scenes' 18 forcing periods at 5,
      2.5 and 1.25 mm, the dam break down to 2 mm.
    methods: [original, subflow, stabilised]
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
         periods: 18, output_interval: 0.001, animation_frames: 40}
      sloshing_T1.7:
        {scene: sloshing_T1.7, kind: sloshing, probe: P1_left, spacings_mm: [5, 2.5, 1.25],
         periods: 18, output_interval: 0.001}
      spheric10:
        {scene: spheric10_lateral_water, kind: rolling, probe: S1, spacings_mm: [4, 3, 2],
         end: 8.0, output_interval: 5.0e-5, realizations: 8}
      # 8 realizations of 10 minutes of the sea state at 5 mm: thousands of impacts
      sloshing_irregular:
        {scene: sloshing_irregular, kind: irregular, probe: P1_left, spacings_mm: [5],
         end: 605.0, output_interval: 0.001, realizations: 8}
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
    regression:
      # the statistical regression check (README, "The study"); k and the floors: see
      # data/baselines/README.md for the measurements behind them
      cases: {sloshing_T1.3: 5, sloshing_T1.7: 5}
      baseline_realizations: 8
      k: 4
      floors: {phase: 0.02, pressure: 0.05, impulse: 0.02, time: 0.005}
      statistics: [primary_phase_median, primary_pressure_median, secondary_pressure_median,
                   impulse_mean, impact_time, impact_pressure, impact_impulse]
