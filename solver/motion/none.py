"""``motion.kind: none``: the tank is at rest."""

import numpy as np

from solver.motion.base import Motion


class NoMotion(Motion):
    """The tank at rest: the body force is gravity alone."""

    kind = "none"

    def displacement(self, t):
        return np.zeros_like(np.asarray(t, dtype=float))

    def acceleration(self, t):
        return np.zeros_like(np.asarray(t, dtype=float))
