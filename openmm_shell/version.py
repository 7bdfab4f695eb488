"""The package's version, in a module of its own so that any layer (the run records it in every
summary) can read it without importing the package's top level."""

__version__ = "0.1.0"
