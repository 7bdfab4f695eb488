"""Every figure of the paper regenerated from this package's runs, and the reproduction report.

``openmm-shell figures [--quick] [--out OUT] [--report PATH]`` runs the figure scripts
``scripts/<name>.py`` installed beside this module (one per figure of the paper and its supplement,
see :data:`FIGURES`) and
writes the report ``OUT/REPRODUCTION.md`` (or ``PATH``): each figure with, for every number or
claim of the paper, the paper's value, this package's value with its uncertainty over independent
seeds, and a verdict computed from the numbers. Everything is written under ``OUT`` (runs in
``OUT/runs``) unless ``--cache`` or ``--report`` name another place.

The modules, each importing only modules listed before it:

- :mod:`~.modes`: run modes (:data:`MODES`), the ensemble scenes and their burn-in;
- :mod:`~.cache`: the run cache (:class:`RunCache`), in which a scene with its overrides is run
  once through :func:`~openmm_shell.run.runner.start_run` and reused by every figure, and the
  logs of a run (:class:`RunData`);
- :mod:`~.claims`: estimates over seeds and claims (:class:`Estimate`, :class:`Claim`) and the
  record of one figure (:class:`FigureResult`);
- :mod:`~.responses`: the single-excitation measurements of Figs. 2, S3 and S4
  (:func:`excitation_response`);
- :mod:`~.context`: what the scripts are given, with the canonical runs of the figures
  (:class:`FigureContext`);
- :mod:`~.compare`: figures that compare variants (:func:`compare_single_excitations`,
  :func:`plot_area_comparison`);
- :mod:`~.report`: the Markdown report (:func:`write_report`);
- :mod:`~.command`: the command (``HELP``, :func:`add_arguments`, :func:`main`) and the scripts'
  entry point (:func:`run_script`).
"""

from openmm_shell.analysis.figures.cache import RUN_MODULES, RunCache, RunData, code_digest, code_files
from openmm_shell.analysis.figures.claims import Claim, Estimate, FigureResult, estimate, pm
from openmm_shell.analysis.figures.command import (
    FIGURES,
    HELP,
    SCRIPTS,
    add_arguments,
    load_script,
    main,
    run_figure,
    run_script,
)
from openmm_shell.analysis.figures.compare import (
    AreaStatistics,
    area_statistics,
    compare_single_excitations,
    plot_area_comparison,
    skewness,
)
from openmm_shell.analysis.figures.context import FigureContext
from openmm_shell.analysis.figures.modes import BURN_IN, ENSEMBLES, MODES, Mode
from openmm_shell.analysis.figures.report import write_report
from openmm_shell.analysis.figures.responses import Response, excitation_response

__all__ = ["BURN_IN", "ENSEMBLES", "FIGURES", "HELP", "MODES", "RUN_MODULES", "SCRIPTS", "AreaStatistics", "Claim",
           "Estimate", "FigureContext", "FigureResult", "Mode", "Response", "RunCache", "RunData", "add_arguments",
           "area_statistics", "code_digest", "code_files", "compare_single_excitations", "estimate",
           "excitation_response", "load_script", "main", "plot_area_comparison", "pm", "run_figure", "run_script",
           "skewness", "write_report"]
