"""Tank motion and the body force in the tank-fixed frame.

The solver works in the tank-fixed frame: walls are at rest and the fluid feels gravity plus the
inertial force ``-x_tank''(t)`` of the accelerating frame, in the MPS step (eq. 4) and in the
sub-flow field (eq. 8) alike.  Pressures are therefore what a sensor on the moving wall reads.

Kinds:

- ``none``: the tank is at rest.
- ``sway``: ``x(t) = A r(t) sin(2 pi t / T)`` with the amplitude ramp
  ``r = 10 s^3 - 15 s^4 + 6 s^5``, ``s = t / (ramp_periods T)`` clipped to [0, 1] (the quintic
  smoothstep: r, r' and r'' are continuous, so the acceleration starts from zero and has no jump
  when the ramp ends).  The acceleration is the exact second derivative.
- ``table``: displacement samples ``t, x`` from a CSV file; x(t) is the quintic interpolating
  spline through them (``scipy.interpolate.make_interp_spline``, k = 5), so the acceleration,
  its second derivative, is continuous (C^3) and passes no noise amplification of finite
  differences.  Before the first sample the tank rests at the first value, after the last at the
  last value (acceleration zero).
"""

import numpy as np


def _smoothstep(s):
    """Quintic ramp and its first two derivatives with respect to s (s clipped to [0, 1])."""
    s = np.clip(s, 0.0, 1.0)
    inside = (s > 0.0) & (s < 1.0)
    r = 10 * s**3 - 15 * s**4 + 6 * s**5
    dr = np.where(inside, 30 * s**2 - 60 * s**3 + 30 * s**4, 0.0)
    ddr = np.where(inside, 60 * s - 180 * s**2 + 120 * s**3, 0.0)
    return r, dr, ddr


def read_table(path):
    """``(t, x)`` arrays of a motion table CSV (header ``t,x`` in s and m)."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    names = data.dtype.names or ()
    if names[:2] != ("t", "x"):
        raise ValueError(f"{path}: motion table needs the header 't,x' (s, m), got {names}")
    t, x = np.atleast_1d(data["t"]), np.atleast_1d(data["x"])
    if len(t) < 6 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(x)):
        raise ValueError(f"{path}: need at least 6 rows with increasing t and finite x")
    return t, x


class TankMotion:
    """Horizontal tank motion of a scene (see the module docstring for the kinds)."""

    def __init__(self, motion, gravity):
        self.kind = motion["kind"]
        self.gravity = float(gravity)
        if self.kind == "sway":
            self.amplitude = float(motion["amplitude"])
            self.omega = 2.0 * np.pi / float(motion["period"])
            self.ramp_time = float(motion["ramp_periods"]) * float(motion["period"])
        elif self.kind == "table":
            from scipy.interpolate import make_interp_spline

            t, x = read_table(motion["file"])
            self.t0, self.t1, self.x0, self.x1 = t[0], t[-1], x[0], x[-1]
            self.spline = make_interp_spline(t, x, k=5)
            self.spline_acceleration = self.spline.derivative(2)

    def _sway(self, t):
        if self.ramp_time > 0.0:
            r, dr, ddr = _smoothstep(t / self.ramp_time)
            dr, ddr = dr / self.ramp_time, ddr / self.ramp_time**2
        else:
            r, dr, ddr = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        s, c, w = np.sin(self.omega * t), np.cos(self.omega * t), self.omega
        x = self.amplitude * r * s
        a = self.amplitude * (ddr * s + 2.0 * dr * w * c - r * w * w * s)
        return x, a

    def displacement(self, t):
        """Tank displacement x_tank(t) (m)."""
        t = np.asarray(t, dtype=float)
        if self.kind == "sway":
            return self._sway(t)[0]
        if self.kind == "table":
            return np.where(
                t <= self.t0,
                self.x0,
                np.where(t >= self.t1, self.x1, self.spline(np.clip(t, self.t0, self.t1))),
            )
        return np.zeros_like(t)

    def acceleration(self, t):
        """Tank acceleration x_tank''(t) (m/s^2)."""
        t = np.asarray(t, dtype=float)
        if self.kind == "sway":
            return self._sway(t)[1]
        if self.kind == "table":
            inside = (t > self.t0) & (t < self.t1)
            return np.where(inside, self.spline_acceleration(np.clip(t, self.t0, self.t1)), 0.0)
        return np.zeros_like(t)

    def body_force(self, t):
        """Body force per unit mass in the tank frame, ``(-x_tank''(t), -g)`` (m/s^2)."""
        return -float(self.acceleration(t)), -self.gravity
