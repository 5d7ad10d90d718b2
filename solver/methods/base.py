"""The interface of a pressure method: what the time loop of :mod:`solver.simulation` asks.

A method owns the state it allocates (arrays beside the particle state of the
:class:`~solver.simulation.Simulation`), one step (moving the particles by ``dt`` and computing
its pressure), the outputs it adds to a run (pressure fields sampled at the probes, on the walls
and in the snapshots; its own diagnostics), the scene section it reads (its schema piece) and its
memory per particle (for the memory guard).  The loop keeps the time step, the neighbour list,
sampling, guards and checkpoints, and never asks which method it runs.

To add a method: a module here with a subclass of :class:`Method`, and an entry in
:data:`solver.methods.METHODS`.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass


@dataclass(frozen=True)
class PressureField:
    """The output names of one pressure a method reports (its arrays: :meth:`Method.field_arrays`):
    the pressure sampled at the probes, averaged over the sensor faces, integrated over the walls
    and written to snapshots, and the momentum of the velocity field it acts on, recorded beside
    the wall forces."""

    probe_variable: str  # time series at the probes
    sensor_variable: str  # time series averaged over the sensor faces (outputs.sensor_faces)
    force_variable: str  # wall force per unit breadth
    momentum_variable: str  # fluid momentum of ``velocity``
    snapshot_variable: str  # per-particle field of a snapshot


@dataclass(frozen=True)
class SolveReport:
    """A linear solve of the last step: accepted if its residual is within the accept factor of
    its tolerance (:func:`solver.simulation.unconverged`)."""

    name: str
    residual: float
    iterations: int
    tolerance: float


class Method(ABC):
    """A pressure method.  Built once per run with the simulation whose particles it moves."""

    #: the scene's ``method`` value
    name: str = ""
    #: a short label for figures and tables
    label: str = ""
    #: the scene sections this class adds to those of the class it builds on: key -> schema
    #: (the scene schema has every registered method's sections, with their defaults)
    schema_pieces: dict[str, dict] = {}
    #: bytes per particle at the default radii (the memory guard, solver.cost)
    bytes_per_particle: int = 0
    #: cost of a particle-step relative to the original method's (scheduling, solver.cost)
    relative_step_cost: float = 1.0
    #: the pressures it reports, first the method's own (outputs ``pressure``, ...)
    fields: tuple[PressureField, ...] = ()
    #: time series it adds: name -> (units, long_name)
    variables: dict[str, tuple[str, str]] = {}
    #: snapshot fields it adds: name -> (units, long_name)
    snapshot_variables: dict[str, tuple[str, str]] = {}
    #: per-sample diagnostics it adds (names in ``variables``; values from :meth:`sample` and
    #: :meth:`interval`)
    diagnostics: tuple[str, ...] = ()

    def __init__(self, sim):
        """Allocate the method's state for the particles of ``sim``."""
        self.sim = sim

    #: names of the per-particle arrays of this object permuted with the particles
    permuted: tuple[str, ...] = ()

    @abstractmethod
    def start(self, dt, timers):
        """The pressure at t = 0 (at rest), so that sample 0 is a solved state."""

    @abstractmethod
    def step(self, t, dt, timers):
        """Advance the particles from ``t`` by ``dt``; return ``(iterations, vmax)`` of the
        particle pressure solve and the largest particle speed after the step."""

    @abstractmethod
    def field_arrays(self):
        """``(pressure, velocity)`` arrays of each of :attr:`fields`, in that order."""

    @abstractmethod
    def solves(self):
        """The :class:`SolveReport` of each linear solve of the last step, in order."""

    def check(self):
        """A guard code of :mod:`solver.guards` for the method's own fields (OK if none)."""
        from solver.guards import OK

        return OK

    def free_surface_particles(self):
        """Number of Dirichlet particles of the last particle pressure solve."""
        return 0

    def sample(self):
        """Diagnostics of this method at an output sample, name -> value."""
        return {}

    def interval(self, steps):
        """Diagnostics accumulated over the ``steps`` steps since the last sample, name -> value
        (every sample that falls in one step gets the same values)."""
        return {}

    def restart_interval(self):
        """Restart the accumulators of :meth:`interval` after the samples of a step."""
        return None

    def on_rebuild(self):
        """Called after the neighbour list was rebuilt (buffers that grow with it)."""
        return None
