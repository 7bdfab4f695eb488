"""The package's native OpenMM plugin: a C++ ``ShellForce`` and ``FrictionLeapfrogIntegrator``.

The plugin's sources are in ``plugin/`` at the top of the repository; ``pip install .`` builds them
(scikit-build-core + CMake) against the OpenMM SDK inside the ``openmm`` wheel and installs the
libraries and the SWIG module into this folder.  Importing this module imports ``openmm``, loads the
kernel libraries with ``openmm.Platform.loadPluginLibrary`` (Reference and CPU; OpenCL and CUDA
where they were built and the platform is present) and imports the bindings.

Attributes
----------
AVAILABLE : bool
    True when the compiled plugin is installed and loaded.
UNAVAILABLE_REASON : str
    Why it is not (empty when AVAILABLE), e.g. the build found no C++ compiler.
ShellForce : type or None
    ``openmm.Force`` subclass: springs (cubic or Hookean) plus hydrostatic pressure on closed
    triangulated shells, with area feedback and excitation windows.  None when not AVAILABLE.
FrictionLeapfrogIntegrator : type or None
    ``openmm.Integrator`` subclass: the friction leapfrog of Eqs. 5-6 (the C++
    ``FrictionLeapfrogIntegrator``), with the name and the signature ``(dt, friction, feedback=None,
    temperature=0.0, noise_seed=0)`` of the package's CustomIntegrator
    ``openmm_shell.FrictionLeapfrogIntegrator``, except that the feedback is the force's here (the
    integrator refuses any but None).  None when not AVAILABLE.
NativeFrictionLeapfrogIntegrator : type or None
    The same class under its former name, kept so that existing scripts and references still work.
shell_force : function or None
    :func:`openmm_shell.native.builders.shell_force`: a network in, a ``ShellForce`` out (its
    triangles and springs in one array call each).  None when not AVAILABLE.
ShellRecorder : type or None
    Records a run's rows in C++ while a Context steps (areas, pressures, chosen triangle areas and
    spring lengths, and a flag per shell for the run's checks).  None when not AVAILABLE.
LIBRARY_DIR : str
    The folder holding the compiled libraries ("" when not AVAILABLE).
PLATFORMS : tuple of str
    The OpenMM platforms the plugin has kernels for in this process: ("Reference", "CPU"), plus
    "OpenCL" and "CUDA" where their kernel libraries were built and loaded (empty when not AVAILABLE).
GPU_UNAVAILABLE : dict of str to str
    For "OpenCL" and "CUDA" when not in PLATFORMS: why (not built, the platform is missing, or the
    library failed to load).

Use ``ShellForce.cast(system.getForce(i))`` and ``NativeFrictionLeapfrogIntegrator.cast(integrator)``
to get the native class back from a plain ``openmm.Force`` / ``openmm.Integrator`` (e.g. after
``XmlSerializer.deserialize`` or ``Context.getIntegrator()``).  The cast object is a view of the same
C++ object: it keeps its argument alive and never owns the object itself; its ``thisown`` is its
argument's (through a cast of a cast too). So a cast dropped at once frees nothing
(``NativeFrictionLeapfrogIntegrator.cast(context.getIntegrator()).setTemperature(kT)``), and
``system.addForce(ShellForce.cast(openmm.XmlSerializer.deserialize(xml)))`` moves the deserialized
object's ownership to the System. ``copy.copy`` of either class is an independent object.
"""

from __future__ import annotations

import os

import openmm

from openmm_shell.platforms import NATIVE_PLATFORMS, OPTIONAL_NATIVE_PLATFORMS

__all__ = ["AVAILABLE", "UNAVAILABLE_REASON", "LIBRARY_DIR", "PLATFORMS", "GPU_UNAVAILABLE", "ShellForce",
           "FrictionLeapfrogIntegrator", "NativeFrictionLeapfrogIntegrator", "ShellRecorder", "shell_force"]

#: The kernel libraries built on every machine (one per platform of
#: :data:`openmm_shell.platforms.NATIVE_PLATFORMS`), and the optional GPU ones by platform: the file
#: names are the plugin build's own (CMakeLists.txt), the platforms come from the table.
KERNEL_LIBRARIES = tuple(f"libOpenMMShell{p}.so" for p in NATIVE_PLATFORMS)
GPU_LIBRARIES = {p: f"libOpenMMShell{p}.so" for p in OPTIONAL_NATIVE_PLATFORMS}


def _status_file(name: str) -> str:
    """The text the build wrote into BUILD_STATUS ("built: ..." or "unavailable: <reason>") or
    GPU_STATUS (one "<platform>: built" or "<platform>: not built: <why>" line each), or ""."""
    for folder in __path__:
        path = os.path.join(folder, name)
        if os.path.isfile(path):
            with open(path, encoding="utf-8") as handle:
                return handle.read().strip()
    return ""


def _build_status() -> str:
    return _status_file("BUILD_STATUS")


def _load_gpu(folder: str) -> tuple[tuple[str, ...], dict[str, str]]:
    """Load each GPU kernel library that was built and whose OpenMM platform is present: the
    platforms loaded, and why each other one is not."""
    built = dict(line.split(": ", 1) for line in _status_file("GPU_STATUS").splitlines() if ": " in line)
    present = {openmm.Platform.getPlatform(i).getName() for i in range(openmm.Platform.getNumPlatforms())}
    loaded, reasons = [], {}
    for platform, name in GPU_LIBRARIES.items():
        path = os.path.join(folder, name)
        if not os.path.isfile(path):
            reasons[platform] = f"the {platform} kernels were {built.get(platform, 'not built')}"
        elif platform not in present:
            reasons[platform] = f"OpenMM has no {platform} platform here ({openmm.Platform.getPluginLoadFailures()})"
        else:
            try:
                openmm.Platform.loadPluginLibrary(path)
                loaded.append(platform)
            except Exception as exc:  # openmm.OpenMMException
                reasons[platform] = f"openmm could not load the kernel library {path}: {exc}"
    return tuple(loaded), reasons


def _load():
    """Import the bindings and load the kernel libraries; return (module or None, reason)."""
    status = _build_status()
    if status.startswith("unavailable:"):
        return None, "the native plugin was not built: " + status.removeprefix("unavailable:").strip()
    try:
        from . import shellplugin
    except (ImportError, OSError) as exc:
        hint = status or "no build status found: the package was not installed with pip (scikit-build-core)"
        return None, f"the native plugin's Python module could not be imported ({exc}); build: {hint}"
    folder = os.path.dirname(os.path.abspath(shellplugin.__file__))
    for name in KERNEL_LIBRARIES:
        path = os.path.join(folder, name)
        if not os.path.isfile(path):
            return None, f"the native plugin's kernel library {name} is missing from {folder}"
        try:
            openmm.Platform.loadPluginLibrary(path)
        except Exception as exc:  # openmm.OpenMMException: the library could not be loaded
            return None, f"openmm could not load the kernel library {path}: {exc}"
    return shellplugin, ""


_module, UNAVAILABLE_REASON = _load()
AVAILABLE: bool = _module is not None
if _module is not None:
    LIBRARY_DIR: str = os.path.dirname(os.path.abspath(_module.__file__))
    ShellForce = _module.ShellForce
    FrictionLeapfrogIntegrator = _module.FrictionLeapfrogIntegrator
    NativeFrictionLeapfrogIntegrator = _module.NativeFrictionLeapfrogIntegrator
    ShellRecorder = _module.ShellRecorder
    from openmm_shell.native.builders import shell_force
    _gpu, GPU_UNAVAILABLE = _load_gpu(LIBRARY_DIR)
    PLATFORMS: tuple[str, ...] = (*NATIVE_PLATFORMS, *_gpu)
else:
    LIBRARY_DIR = ""
    ShellForce = None
    FrictionLeapfrogIntegrator = None
    NativeFrictionLeapfrogIntegrator = None
    ShellRecorder = None
    shell_force = None
    PLATFORMS = ()
    GPU_UNAVAILABLE = dict.fromkeys(GPU_LIBRARIES, UNAVAILABLE_REASON)
