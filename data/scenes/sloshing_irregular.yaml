# The Hu, Kashiwagi & Kishev (2004) tank of sloshing_T1.3 (0.60 m long, 0.06 m of water, sensor
# P1 on each end wall 0.05 m above the floor) under IRREGULAR sway (issue 37): a JONSWAP
# displacement spectrum (solver.motion.irregular) with its peak at the regular case's period,
# Tp = 1.3 s, below the tank's linear natural period T_1 = 1.59 s as there, and a significant
# double amplitude 4 sqrt(m0) = 0.12 m, the double amplitude of the regular case's 0.06 m sway
# (so the two cases share a scale; neither value is fitted to a load). The seed draws one
# realization of the sea state; the study's ensemble members take seeds 1, 2, ...
# (study.cases.run_overrides), independent realizations of the same spectrum.
name: sloshing_irregular
description: Hu-Kashiwagi-Kishev sloshing tank, depth 0.06 m, irregular JONSWAP sway, Tp = 1.3 s.
method: stabilised
tank: {length: 0.6, height: 0.3}
fluid:
  blocks: [{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.06}]
resolution:
  l0: 0.005
time:
  end: 80.0          # 5 s ramp, then 75 s of the sea state (about 58 peak periods)
  output_interval: 0.001
motion:
  kind: irregular
  significant_amplitude: 0.12
  peak_period: 1.3
  gamma: 3.3
  seed: 0
  ramp_time: 5.0
probes:
  P1_left: {x: 0.0, y: 0.05}
  P1_right: {x: 0.6, y: 0.05}
gauges:
  left_wall: {x: 0.0}
  right_wall: {x: 0.6}
