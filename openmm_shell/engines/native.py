"""The native engine: R shells in one Context through the package's C++ plugin
(:mod:`openmm_shell.native`): one ``ShellForce`` holding every replica's springs, triangles,
pressure or area feedback (Eqs. 1, 8, 12-13) and excitation windows, and the native friction
leapfrog (Eqs. 5-6). Nothing happens on the host between two records: the windows are
evaluated from the Context's step counter and each shell's feedback from its own area.
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines.base import Engine
from openmm_shell.model.network import ShellNetwork, stack_indices

#: The platforms the plugin has kernels for.
NATIVE_PLATFORMS = ("Reference", "CPU")


class NativeEngine(Engine):
    """R independent shells of one network in one Context of the native plugin.

    Parameters are those of :class:`~openmm_shell.engines.base.Engine`. Raises RuntimeError
    with the reason when the plugin is not built (``openmm_shell.native.AVAILABLE``).
    """

    name = "native"

    def __init__(self, network: ShellNetwork, replicas: int, platform: mm.Platform,
                 properties: dict[str, str] | None = None, **physics: Any) -> None:
        from openmm_shell import native

        if not native.AVAILABLE:
            raise RuntimeError(f"the native engine is not available: {native.UNAVAILABLE_REASON}")
        super().__init__(network, replicas, platform, properties, **physics)
        n = network.n_vertices
        system = mm.System()
        for _ in range(replicas * n):
            system.addParticle(self.mass)
        self.force = native.ShellForce()
        self.force.setSpringLaw(native.ShellForce.Cubic if self.spring_law == "cubic" else native.ShellForce.Hookean)
        self.force.setExcitation(self.excitation.stiffness, self.excitation.length_factor)
        for r in range(replicas):
            shell = self.force.addShell(self.pressure)
            if self.feedback is not None:
                f = self.feedback
                self.force.setShellFeedback(shell, int(f.gain), f.p0, f.A0, f.Amax)
            for a, b, c in (network.triangles + r * n).tolist():
                self.force.addTriangle(shell, a, b, c)
        rest = np.tile(network.rest_lengths, replicas).tolist()
        for (a, b), length in zip(stack_indices(network.springs, replicas, n).tolist(), rest, strict=True):
            self.force.addSpring(a, b, self.spring_constant, length)
        for bond, on, off in zip(self.windows.bonds.tolist(), self.windows.on.tolist(), self.windows.off.tolist(),
                                 strict=True):
            self.force.addWindow(bond, on, off)
        system.addForce(self.force)
        self.integrator = native.NativeFrictionLeapfrogIntegrator(self.dt, self.friction)
        self.context = mm.Context(system, self.integrator, platform, properties or {})
        self.set_state(network.positions)

    @property
    def precision(self) -> str:
        """The plugin's kernels compute and integrate in double precision on Reference and CPU."""
        return "double"

    def step(self, n_steps: int) -> None:
        self.integrator.step(int(n_steps))
        self.step_count += int(n_steps)

    def counters(self) -> dict[str, Any]:
        return {"excitation_windows": len(self.windows.on)}

    def save_state(self) -> dict[str, Any]:
        """The Context checkpoint (positions, velocities, time and step counter, which drives
        the windows; base64) and the step."""
        return {"openmm": base64.b64encode(self.context.createCheckpoint()).decode("ascii"), "step": self.step_count}

    def load_state(self, state: dict[str, Any]) -> None:
        self.context.loadCheckpoint(base64.b64decode(state["openmm"]))
        self.step_count = int(state["step"])
        self.context.setStepCount(self.step_count)
