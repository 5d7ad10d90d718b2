"""``motion.kind: sway``: a horizontal sine with a smooth amplitude ramp.

``x(t) = A r(t) sin(2 pi t / T)`` with the amplitude ramp ``r = 10 s^3 - 15 s^4 + 6 s^5``,
``s = t / (ramp_periods T)`` clipped to [0, 1] (the quintic smoothstep: r, r' and r'' are
continuous, so the acceleration starts from zero and has no jump when the ramp ends).  The
acceleration is the exact second derivative.
"""

import numpy as np

from solver.motion.base import Motion, smoothstep
from solver.schema import number


class Sway(Motion):
    """Forced horizontal oscillation of the tank (the paper's sloshing cases)."""

    kind = "sway"
    parameters = {
        "amplitude": number("Sway amplitude (m).", exclusiveMinimum=0),
        "period": number("Forcing period (s).", exclusiveMinimum=0),
        "ramp_periods": number(
            "Periods over which the amplitude ramps up smoothly (quintic smoothstep); "
            "project default.",
            minimum=0,
            default=3.0,
        ),
    }
    required = ("amplitude", "period")

    def __init__(self, gravity, amplitude, period, ramp_periods):
        super().__init__(gravity)
        self.amplitude = float(amplitude)
        self.omega = 2.0 * np.pi / float(period)
        self.ramp_time = float(ramp_periods) * float(period)

    def _sway(self, t):
        if self.ramp_time > 0.0:
            r, dr, ddr = smoothstep(t / self.ramp_time)
            dr, ddr = dr / self.ramp_time, ddr / self.ramp_time**2
        else:
            r, dr, ddr = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        s, c, w = np.sin(self.omega * t), np.cos(self.omega * t), self.omega
        x = self.amplitude * r * s
        a = self.amplitude * (ddr * s + 2.0 * dr * w * c - r * w * w * s)
        return x, a

    def displacement(self, t):
        return self._sway(np.asarray(t, dtype=float))[0]

    def acceleration(self, t):
        return self._sway(np.asarray(t, dtype=float))[1]
