# Lobovsky, Botia-Vera, Castellana, Mas-Soler & Souto-Iglesias (2014), "Experimental investigation
# of dynamic pressure loads during dam break", J. Fluids Struct. 48, 407-434: H = 300 mm case.
# Tank 1.61 m long and 0.6 m high; water column 0.6 m long and 0.3 m high against the left wall;
# pressure sensors on the right wall with centres 3, 15, 30 and 80 mm above the floor; water-level
# gauges at x = 0.300, 0.865, 1.114 and 1.3625 m from the left wall.
name: dambreak_lobovsky
description: Lobovsky et al. (2014) dam break, H = 300 mm.
method: original
tank: {length: 1.61, height: 0.6}
fluid:
  blocks: [{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.3}]
resolution:
  l0: 0.01
time:
  end: 1.5
  output_interval: 0.001
probes:
  sensor1: {x: 1.61, y: 0.003}
  sensor2: {x: 1.61, y: 0.015}
  sensor3: {x: 1.61, y: 0.030}
  sensor4: {x: 1.61, y: 0.080}
gauges:
  H1: {x: 0.300}
  H2: {x: 0.865}
  H3: {x: 1.114}
  H4: {x: 1.3625}
outputs:
  surge_front: true
