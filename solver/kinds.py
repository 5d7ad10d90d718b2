"""Particle kinds (stored as int8 in the particle arrays)."""

FLUID = 0
#: wall particle: fixed to the tank, takes part in the pressure Poisson equation
WALL = 1
#: dummy wall particle: fixed, only completes the number density near the walls
DUMMY = 2

NAMES = {FLUID: "fluid", WALL: "wall", DUMMY: "dummy"}
