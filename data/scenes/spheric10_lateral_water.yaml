# SPHERIC benchmark test 10, "Sloshing in a rolling rectangular tank: impact pressure"
# (Souto-Iglesias & Botia-Vera, 2011/2012), lateral impact with water.  Set-up facts from the
# benchmark document (issue 21): tank inside 900 mm x 508 mm (breadth 62 mm: 2D here), water
# 93 mm deep at 19 C (998 kg/m3, 8.94e-4 Pa s), roll about the centre of the tank bottom, a
# positive angle lowering the left wall.  The measured roll record follows, for t >= 0.4 s,
# theta = 3.982 deg sin(2 pi (t - 0.1704 s) / 1.6365 s) - 0.030 deg within 0.05 deg, the tank
# starting from rest; here the fitted sinusoid with the smooth start of solver.motion.roll over
# 0.4 s (angle and rate zero at t = 0, on the sinusoid from 0.4 s).  Sensor 1 on the left wall,
# centre 93 mm above the bottom.  The lateral impact entraps air, which this single-phase model
# leaves out.  The measured peaks of 102 repetitions are in
# data/experiments/spheric10_lateral_water/ (the description's "blind" predates them; it is
# kept so that the scene's fingerprint and its baselines stay).  Linear theory: T_1 = 1.917 s for the 93 mm fill (solver.analysis.theory).
name: spheric10_lateral_water
description: SPHERIC test 10, rolling tank, lateral impact, water 93 mm, sensor 1 (blind).
method: original
tank: {length: 0.9, height: 0.508}
fluid:
  blocks: [{x0: 0.0, y0: 0.0, x1: 0.9, y1: 0.093}]
  density: 998.0
  viscosity: 8.958e-7  # 8.94e-4 Pa s / 998 kg/m3
resolution:
  l0: 0.004
time:
  end: 8.0  # the first four impacts at S1 (about 2.4, 4.0, 5.6 and 7.3 s) and their decay
  output_interval: 5.0e-5  # 20 kHz: the sensor rate of the impact statistics
motion:
  kind: roll
  amplitude_deg: 3.982
  period: 1.6365
  phase_time: 0.1704
  offset_deg: -0.030
  ramp_time: 0.4
  pivot_x: 0.45
probes:
  S1: {x: 0.0, y: 0.093}
gauges:
  left_wall: {x: 0.0}
  right_wall: {x: 0.9}
