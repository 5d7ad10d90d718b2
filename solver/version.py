"""The solver's version (its own module, so that output.py records it without importing the
package, whose ``__init__`` imports the loop that imports output.py)."""

__version__ = "0.1.0"
