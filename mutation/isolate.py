"""pytest plugin for mutation runs in a copy of the repository (mutation/run.sh): drop the
editable install's import redirect so that ``import openmm_shell`` reads the copy, whose files
cosmic-ray mutates, not the working tree. The compiled plugin stays in the working tree, so the
copy runs without it (``openmm_shell.native.AVAILABLE`` is False), which the model modules' tests
do not need."""

import os
import sys

sys.meta_path[:] = [f for f in sys.meta_path if "ScikitBuildRedirectingFinder" not in type(f).__name__]
sys.path.insert(0, os.getcwd())
for name in [n for n in sys.modules if n == "openmm_shell" or n.startswith("openmm_shell.")]:
    del sys.modules[name]
