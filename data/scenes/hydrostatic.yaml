# Still water 0.3 m deep in a 0.3 m x 0.4 m tank: the hydrostatic check, p = rho g d at the probes.
name: hydrostatic
description: Still water 0.3 m deep in a 0.3 m x 0.4 m tank; probes on the right wall.
method: original
tank: {length: 0.3, height: 0.4}
fluid:
  blocks: [{x0: 0.0, y0: 0.0, x1: 0.3, y1: 0.3}]
resolution:
  l0: 0.0075          # H / 40
time:
  end: 2.0
  output_interval: 0.01
probes:               # on the right wall, depths 0.25, 0.20, 0.15, 0.10 m below the surface
  d250: {x: 0.3, y: 0.05}
  d200: {x: 0.3, y: 0.10}
  d150: {x: 0.3, y: 0.15}
  d100: {x: 0.3, y: 0.20}
gauges:
  middle: {x: 0.15}
