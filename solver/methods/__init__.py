"""The pressure methods: a registry from the scene's ``method`` to its implementation.

- ``original``: the original MPS method (eqs. 1-7), :mod:`solver.methods.original`;
- ``subflow``: the paper's present method, the MPS step plus the sub-flow pressure of eqs. 8-11,
  :mod:`solver.methods.subflow`;
- ``stabilised``: beyond the paper, a refined MPS pressure (the pairwise-antisymmetric gradient,
  the space potential free surface, the mixed source, a dynamic stabilisation),
  :mod:`solver.methods.stabilised`.

A further method is one module with a :class:`~solver.methods.base.Method` subclass and one entry
here; the scene schema, the memory guard, the output recorder and the study read this registry.
"""

from solver.methods.base import Method, PressureField, SolveReport
from solver.methods.original import OriginalMethod
from solver.methods.stabilised import StabilisedMethod
from solver.methods.subflow import SubflowMethod

#: scene ``method`` -> implementation
METHODS: dict[str, type[Method]] = {
    OriginalMethod.name: OriginalMethod,
    SubflowMethod.name: SubflowMethod,
    StabilisedMethod.name: StabilisedMethod,
}


def method_class(name):
    """The implementation of the scene's ``method`` (KeyError naming the registered ones)."""
    try:
        return METHODS[name]
    except KeyError:
        raise KeyError(f"method {name!r} is not registered: one of {', '.join(METHODS)}") from None


__all__ = ["METHODS", "Method", "PressureField", "SolveReport", "method_class"]
