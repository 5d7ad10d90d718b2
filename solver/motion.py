"""Tank motion and the body force in the tank-fixed frame.

The solver works in the tank-fixed frame: walls are at rest and the fluid feels gravity plus the
inertial force ``-x_tank''(t)`` of the accelerating frame.
"""

import numpy as np


class TankMotion:
    """Horizontal tank motion of a scene; ``kind: none`` keeps the tank at rest."""

    def __init__(self, motion, gravity):
        self.kind = motion["kind"]
        self.gravity = float(gravity)

    def displacement(self, t):
        """Tank displacement x_tank(t) (m)."""
        return np.zeros_like(np.asarray(t, dtype=float))

    def acceleration(self, t):
        """Tank acceleration x_tank''(t) (m/s^2)."""
        return np.zeros_like(np.asarray(t, dtype=float))

    def body_force(self, t):
        """Body force per unit mass in the tank frame, ``(-x_tank''(t), -g)`` (m/s^2)."""
        return -float(self.acceleration(t)), -self.gravity
