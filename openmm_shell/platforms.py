"""The OpenMM platforms the package runs on and what each one can do: one table that the scene
schema, the command line, the engines, the memory estimate and the benchmarks read.

It imports nothing of OpenMM, so that every layer (and ``openmm-shell --help``) can read it at
no cost. Which native kernels were actually built and loaded in this process is the plugin's
own fact: ``openmm_shell.native.PLATFORMS``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Platform:
    """What one OpenMM platform can do for this package.

    Attributes
    ----------
    name : str
        OpenMM's name of the platform (``integrator.platform`` in a scene).
    precisions : tuple of str
        The precisions it can run, the default first. Reference is double only; the CPU platform
        has no Precision property (it computes forces in single precision and integrates in double).
    native : str
        Whether the native plugin has kernels there: ``"always"`` (built on every machine the
        plugin builds on) or ``"optional"`` (built where the platform's toolkit is found).
    device : bool
        A device (GPU) platform: it queues its kernels and returns at once, so a timer must wait
        for them; a host platform runs each step before returning.
    holds_all_windows : bool
        The windowed engine holds every excitation window from the start (slots = the busiest
        bond's windows) on this platform; elsewhere it holds 2 per bond and reloads them.
    """

    name: str
    precisions: tuple[str, ...]
    native: str
    device: bool
    holds_all_windows: bool


#: The platforms a scene can name, in the order they are listed and tried.
TABLE: tuple[Platform, ...] = (
    Platform("Reference", ("double",), native="always", device=False, holds_all_windows=False),
    Platform("CPU", ("mixed",), native="always", device=False, holds_all_windows=False),
    Platform("OpenCL", ("mixed", "single", "double"), native="optional", device=True, holds_all_windows=True),
    Platform("CUDA", ("mixed", "single", "double"), native="optional", device=True, holds_all_windows=True),
)
#: The platforms by name.
BY_NAME: dict[str, Platform] = {p.name: p for p in TABLE}
#: The OpenMM platforms a scene can name (``integrator.platform``).
PLATFORMS: tuple[str, ...] = tuple(BY_NAME)
#: Precisions each platform can run; the first is the default.
PRECISIONS: dict[str, tuple[str, ...]] = {p.name: p.precisions for p in TABLE}
#: The host platforms (each step has run when ``step`` returns).
HOST_PLATFORMS: tuple[str, ...] = tuple(p.name for p in TABLE if not p.device)
#: The device (GPU) platforms.
DEVICE_PLATFORMS: tuple[str, ...] = tuple(p.name for p in TABLE if p.device)
#: The platforms the native plugin has kernels for on every machine it builds on.
NATIVE_PLATFORMS: tuple[str, ...] = tuple(p.name for p in TABLE if p.native == "always")
#: The platforms it may have kernels for, where their toolkit was found at build time.
OPTIONAL_NATIVE_PLATFORMS: tuple[str, ...] = tuple(p.name for p in TABLE if p.native == "optional")
#: The platforms on which the windowed engine holds every window from the start.
ALL_WINDOWS_PLATFORMS: tuple[str, ...] = tuple(p.name for p in TABLE if p.holds_all_windows)

