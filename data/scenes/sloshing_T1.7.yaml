# Sloshing under forced horizontal sway, the experiment of Hu, Kashiwagi & Kishev (2004, RIAM;
# cited by Sueyoshi, Kisev & Kashiwagi as Hu & Kishev 2004) as published by others who reproduced
# it (set-up facts and sources: data/reference/hu_kashiwagi_kishev_2004/): tank 0.60 m long,
# water depth 0.06 m, sway amplitude 0.06 m, period 1.7 s; sensor P1 on the end wall 0.05 m above
# the floor.  The tank height is not published: 0.30 m (check the run-up stays below the roof).
# Particle spacing l0 = 2.5 mm as in the paper (its "I0 = 2.5 (mm)").  Linear theory gives
# T_1 = 1.59 s for this tank (solver.analysis.theory.sloshing_natural_period).
name: sloshing_T1.7
description: Hu-Kashiwagi-Kishev sloshing tank, depth 0.06 m, sway 0.06 m at T = 1.7 s.
method: original     # the workflow runs both methods; the sub-flow method is not stable yet
tank: {length: 0.6, height: 0.3}
fluid:
  blocks: [{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.06}]
resolution:
  l0: 0.0025
time:
  end: 30.6          # 18 forcing periods
  output_interval: 0.001
motion:
  kind: sway
  amplitude: 0.06
  period: 1.7
  ramp_periods: 3
probes:
  P1_left: {x: 0.0, y: 0.05}
  P1_right: {x: 0.6, y: 0.05}
gauges:
  left_wall: {x: 0.0}
  right_wall: {x: 0.6}
# one period after the ramp (periods 3 to 4), 8 phases
snapshots: [5.1, 5.3125, 5.525, 5.7375, 5.95, 6.1625, 6.375, 6.5875]
# the end-wall forces and the fluid momentum: the wall force balance (solver/analysis/forces.py)
outputs: {wall_forces: true}
