"""Analytic reference results used to check and scale the MPS simulations.

All quantities are SI (m, s, kg, Pa, rad/s).

Sources
-------
* Linear sloshing in a 2D rectangular tank (potential flow, small amplitude): O. M. Faltinsen and
  A. N. Timokha, *Sloshing*, Cambridge University Press, 2009, natural sloshing modes of a
  rectangular tank: ``omega_n**2 = g k_n tanh(k_n h)`` with ``k_n = n pi / L``.
* Dam-break scalings: J. C. Martin and W. J. Moyce (1952), "Part IV. An experimental study of the
  collapse of liquid columns on a rigid horizontal plane", Phil. Trans. R. Soc. Lond. A 244,
  312-324.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

STANDARD_GRAVITY = 9.81
"""Gravitational acceleration used throughout the project, m/s^2."""

WATER_DENSITY = 1000.0
"""Density of water used throughout the project, kg/m^3."""


def _positive(name: str, value: ArrayLike) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if np.any(~np.isfinite(array)) or np.any(array <= 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return array


def _mode_numbers(mode: ArrayLike) -> np.ndarray:
    modes = np.asarray(mode)
    if modes.dtype.kind not in "iuf" or np.any(modes < 1) or np.any(modes != np.round(modes)):
        raise ValueError(f"mode must be a positive integer (or array of them), got {mode!r}")
    return modes.astype(float)


def sloshing_wavenumber(length: float, mode: ArrayLike = 1) -> float | np.ndarray:
    """Wavenumber of the n-th natural sloshing mode of a rectangular tank.

    ``k_n = n pi / L`` (1/m), L the tank length (m) and n = 1, 2, ... the mode number
    (Faltinsen & Timokha 2009, natural modes of a 2D rectangular tank: the free-surface
    elevation is ``cos(k_n x)`` with zero normal velocity on both end walls).
    """
    k = _mode_numbers(mode) * np.pi / _positive("length", length)
    return float(k) if np.ndim(k) == 0 else k


def sloshing_natural_frequency(
    length: float, depth: float, mode: ArrayLike = 1, gravity: float = STANDARD_GRAVITY
) -> float | np.ndarray:
    """Natural circular frequency of the n-th linear sloshing mode (rad/s).

    ``omega_n = sqrt(g k_n tanh(k_n h))`` with ``k_n = n pi / L``, h the still-water depth (m)
    (linear potential-flow dispersion relation for a rectangular tank; Faltinsen & Timokha,
    *Sloshing*, CUP 2009). Limits: ``k h -> 0`` gives ``k sqrt(g h)``, ``k h -> inf`` gives
    ``sqrt(g k)``.
    """
    k = np.asarray(sloshing_wavenumber(length, mode), dtype=float)
    h = _positive("depth", depth)
    g = _positive("gravity", gravity)
    omega = np.sqrt(g * k * np.tanh(k * h))
    return float(omega) if np.ndim(omega) == 0 else omega


def sloshing_natural_period(
    length: float, depth: float, mode: ArrayLike = 1, gravity: float = STANDARD_GRAVITY
) -> float | np.ndarray:
    """Natural period of the n-th linear sloshing mode (s).

    ``T_n = 2 pi / omega_n`` with ``omega_n = sqrt(g k_n tanh(k_n h))``, ``k_n = n pi / L``
    (Faltinsen & Timokha 2009). For L = 0.6 m, h = 0.06 m, g = 9.81 m/s^2: T_1 = 1.5895 s.
    """
    period = 2.0 * np.pi / np.asarray(sloshing_natural_frequency(length, depth, mode, gravity))
    return float(period) if np.ndim(period) == 0 else period


def hydrostatic_pressure(
    depth_below_surface: ArrayLike,
    density: float = WATER_DENSITY,
    gravity: float = STANDARD_GRAVITY,
) -> float | np.ndarray:
    """Hydrostatic gauge pressure ``p = rho g d`` (Pa) at depth d (m) below a free surface.

    Follows from the vertical momentum balance of fluid at rest, ``dp/dz = -rho g``, with p = 0
    (gauge) at the free surface. Negative depths (points above the surface) are rejected.
    """
    d = np.asarray(depth_below_surface, dtype=float)
    if np.any(d < 0.0):
        raise ValueError("depth_below_surface must be >= 0 (points above the surface are dry)")
    p = _positive("density", density) * _positive("gravity", gravity) * d
    return float(p) if np.ndim(p) == 0 else p


class DambreakScales(NamedTuple):
    """Martin & Moyce (1952) scale factors for a column of width a.

    ``surge_time_factor`` = sqrt(2 g / a) (1/s): T = t * surge_time_factor (surge front).
    ``column_time_factor`` = sqrt(g / a) (1/s): tau = t * column_time_factor (residual column).
    ``length_scale`` = a (m): Z = x / a; H = h / (n^2 a).
    """

    surge_time_factor: float
    column_time_factor: float
    length_scale: float


def dambreak_scales(column_width: float, gravity: float = STANDARD_GRAVITY) -> DambreakScales:
    """Martin & Moyce (1952) nondimensionalisation factors for a column of width a (m).

    Surge front: ``T = t sqrt(2 g / a)``, ``Z = x / a``; residual column at the back wall:
    ``tau = t sqrt(g / a)``, ``H = h / (n^2 a)`` with ``n^2 a`` the initial column height
    (J. C. Martin and W. J. Moyce, Phil. Trans. R. Soc. Lond. A 244, 312-324, 1952).
    """
    a = float(_positive("column_width", column_width))
    g = float(_positive("gravity", gravity))
    return DambreakScales(
        surge_time_factor=float(np.sqrt(2.0 * g / a)),
        column_time_factor=float(np.sqrt(g / a)),
        length_scale=a,
    )


def surge_front_nondim(
    t: ArrayLike, x: ArrayLike, a: float, g: float = STANDARD_GRAVITY
) -> tuple[np.ndarray, np.ndarray]:
    """Nondimensional surge-front history (T, Z) of Martin & Moyce (1952).

    ``T = t sqrt(2 g / a)``, ``Z = x / a``; t the time since release (s), x the front position
    measured from the back wall (m), a the initial column width (m).
    """
    scales = dambreak_scales(a, g)
    time = np.asarray(t, dtype=float)
    front = np.asarray(x, dtype=float)
    return time * scales.surge_time_factor, front / scales.length_scale


def column_height_nondim(
    t: ArrayLike,
    h: ArrayLike,
    a: float,
    n_squared: float,
    g: float = STANDARD_GRAVITY,
) -> tuple[np.ndarray, np.ndarray]:
    """Nondimensional residual-column history (tau, H) of Martin & Moyce (1952).

    ``tau = t sqrt(g / a)``, ``H = h / (n^2 a)``; t the time since release (s), h the height of
    the liquid on the back wall (m), a the initial column width (m), n^2 a its initial height.
    """
    scales = dambreak_scales(a, g)
    n2 = float(_positive("n_squared", n_squared))
    time = np.asarray(t, dtype=float)
    height = np.asarray(h, dtype=float)
    return time * scales.column_time_factor, height / (n2 * scales.length_scale)
