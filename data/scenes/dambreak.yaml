# Dam break of Koshizuka & Oka (1996, Nucl. Sci. Eng. 123, 421-434), the geometry of Martin & Moyce
# (1952, Phil. Trans. R. Soc. Lond. A 244, 312-324) with n^2 = 2: a column 0.146 m wide and
# 0.292 m high against the left wall of a tank 0.584 m long.  P1 on the impacted (right) wall,
# 0.02 m above the floor (Sueyoshi, Kisev & Kashiwagi, Fig. 3).
name: dambreak
description: Koshizuka & Oka (1996) dam break, column 0.146 x 0.292 m, tank 0.584 m long.
method: original
tank: {length: 0.584, height: 0.4}
fluid:
  blocks: [{x0: 0.0, y0: 0.0, x1: 0.146, y1: 0.292}]
resolution:
  l0: 0.004
time:
  end: 1.0
  output_interval: 0.001
probes:
  P1: {x: 0.584, y: 0.02}
gauges:
  back_wall: {x: 0.0}   # residual column height (Martin & Moyce Table 6)
outputs:
  surge_front: true
# Martin & Moyce times T = t sqrt(2 g / a) = 1, 2, 3 (a = 0.146 m)
snapshots: [0.0, 0.0862, 0.1725, 0.2587, 0.4, 0.6]
