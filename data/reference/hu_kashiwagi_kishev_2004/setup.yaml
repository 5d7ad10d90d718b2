# Set-up of the Hu-Kashiwagi-Kishev (2004) sloshing experiment. SI units.
# Each fact: value (null = not known), unit, source. See README.md in this folder.
experiment: >-
  Hu, Kashiwagi & Kishev (2004), RIAM; cited by Sueyoshi, Kisev & Kashiwagi as C. Hu, Z. Kishev,
  "Numerical Simulation of Violent Sloshing by CIP-CSL3 Method", Report of RIAM Symposium
  No. 15 ME-S7, 2004, pp. 39-43
facts:
  tank_length:
    value: 0.60
    unit: m
    source: &reproduced >-
      Hu, Kashiwagi & Kishev (2004) set-up as published by others who reproduced the experiment;
      given to the project via its issue tracker
  water_depth:
    value: 0.06
    unit: m
    source: *reproduced
  sway_amplitude:
    value: 0.06
    unit: m
    source: *reproduced
  forcing_motion:
    value: horizontal sinusoidal sway
    unit: null
    source: *reproduced
  forcing_periods:
    value: [0.8, 1.3, 1.7]
    unit: s
    source: >-
      Hu, Kashiwagi & Kishev (2004) set-up as reproduced by others (issue tracker); 1.3 s and
      1.7 s also in the text of Sueyoshi, Kisev & Kashiwagi
  sensor_P1_height_above_floor:
    value: 0.05
    unit: m
    source: *reproduced
  sensor_P1_location:
    value: end wall
    unit: null
    source: *reproduced
  particle_spacing_l0:
    value: 0.0025
    unit: m
    source: Sueyoshi, Kisev & Kashiwagi, caption of Figure 5 (l0 = 2.5 mm)
  tank_height:
    value: null
    unit: m
    source: >-
      not given in any source available to the project; the project uses 0.30 m and checks that
      the run-up stays below the roof (project choice, not a measured fact)
  measured_series_time_origin:
    value: null
    unit: null
    source: not stated in any source available to the project
