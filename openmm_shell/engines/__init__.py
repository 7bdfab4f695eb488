"""Engines: each owns one OpenMM Context holding R >= 1 shells of one network with a scene's
physics, and applies its excitation timelines itself.

=============  ===========================================================================
name           what it is
=============  ===========================================================================
``per-event``  :class:`PerEventEngine`: a plain ``Simulation`` of one shell; a reporter sets
               spring parameters at the exact step of each event (the default for R = 1)
``windowed``   :class:`WindowedEngine`: R shells in one Context; feedback per replica and
               excitation windows on the device (the default for R > 1)
``native``     :class:`NativeEngine`: R shells in one Context of the package's C++ plugin
               (``ShellForce`` + native friction leapfrog); the default where it is built
=============  ===========================================================================
"""

from openmm_shell.engines.base import Engine, equilibrated_shell, relaxed_on
from openmm_shell.engines.native import NativeEngine
from openmm_shell.engines.per_event import PerEventEngine
from openmm_shell.engines.windowed import WindowedEngine

#: Engine classes by their name in scenes (``integrator.engine``) and summaries.
ENGINES: dict[str, type[Engine]] = {cls.name: cls for cls in (PerEventEngine, WindowedEngine, NativeEngine)}

__all__ = ["ENGINES", "Engine", "NativeEngine", "PerEventEngine", "WindowedEngine", "equilibrated_shell", "relaxed_on"]
