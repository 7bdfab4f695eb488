"""Parameter sweeps on a Dask cluster: ``openmm-shell sweep SWEEP.toml --out DIR`` (docs/sweeps.md).

:mod:`~openmm_shell.sweep.spec` reads and validates a sweep file into points,
:mod:`~openmm_shell.sweep.executor` runs them as ``dask.distributed`` tasks, one ordinary run
directory each, and :mod:`~openmm_shell.sweep.results` writes ``results.csv``, ``timings.csv``
and the plots.
"""
