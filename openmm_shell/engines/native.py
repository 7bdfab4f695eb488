"""The native engine: R shells in one Context through the package's C++ plugin
(:mod:`openmm_shell.native`): one ``ShellForce`` holding every replica's springs, triangles,
pressure or area feedback (Eqs. 1, 8, 12-13) and excitation windows, and the native friction
leapfrog (Eqs. 5-6). Nothing happens on the host between two records: the windows are
evaluated from the Context's step counter and each shell's feedback from its own area.

The areas and pressures are read from the plugin's own evaluation on every platform (one force
evaluation at the current positions, then R areas and R pressures), not computed from the
positions in NumPy; on a GPU platform (OpenCL, CUDA) :attr:`NativeEngine.host_traffic` counts what
crosses to the host. A run's rows are recorded in C++ while the Context steps (the plugin's
``ShellRecorder``): Python sees them in batches, a few microseconds per row and shell.
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from typing import Any

import numpy as np
import openmm as mm

from openmm_shell.engines.base import Engine, RowHook
from openmm_shell.engines.records import RowRequest, Rows
from openmm_shell.model.excitations import ExcitationTimeline
from openmm_shell.model.forces import particle_system
from openmm_shell.model.network import ShellNetwork
from openmm_shell.model.physics import PAPER_PHYSICS, ShellPhysics
from openmm_shell.platforms import DEVICE_PLATFORMS


class NativeEngine(Engine):
    """R independent shells of one network in one Context of the native plugin.

    Parameters are those of :class:`~openmm_shell.engines.base.Engine`. Raises RuntimeError
    with the reason when the plugin is not built (``openmm_shell.native.AVAILABLE``).
    """

    name = "native"

    def __init__(self, network: ShellNetwork, replicas: int, platform: mm.Platform,
                 properties: dict[str, str] | None = None, *, physics: ShellPhysics = PAPER_PHYSICS,
                 timelines: Sequence[ExcitationTimeline] = ()) -> None:
        from openmm_shell import native

        if not native.AVAILABLE:
            raise RuntimeError(f"the native engine is not available: {native.UNAVAILABLE_REASON}")
        if platform.getName() not in native.PLATFORMS:
            raise RuntimeError(f"the native engine has no kernels for the {platform.getName()} platform here: "
                               + native.GPU_UNAVAILABLE.get(platform.getName(), f"use one of {native.PLATFORMS}"))
        super().__init__(network, replicas, platform, properties, physics=physics, timelines=timelines)
        p = physics
        system = particle_system(network, p.mass, replicas)
        # Replica r: shell r, particles r*N .. (r+1)*N - 1, springs r*M .. (r+1)*M - 1 (the windows' numbering).
        self.force = native.shell_force(network, pressure=p.pressure, spring_law=p.spring_law, feedback=p.feedback,
                                        replicas=replicas, spring_constant=p.spring_constant, excitation=p.excitation)
        for bond, on, off in zip(self.windows.bonds.tolist(), self.windows.on.tolist(), self.windows.off.tolist(),
                                 strict=True):
            self.force.addWindow(bond, on, off)
        system.addForce(self.force)
        self.integrator = native.FrictionLeapfrogIntegrator(p.dt, p.friction, temperature=p.temperature,
                                                            noise_seed=p.noise_seed)
        self.context = mm.Context(system, self.integrator, platform, properties or {})
        self.on_device = platform.getName() in DEVICE_PLATFORMS
        #: Host <-> device transfers the engine asked for on a GPU platform: calls and bytes.
        self.host_traffic = {"calls": 0, "bytes": 0}
        self._readout: tuple[int, np.ndarray, np.ndarray] | None = None
        self._recorder: tuple[RowRequest, Any] | None = None  # the ShellRecorder of the last request
        self._evaluated_at: int | None = None  # the step of the force's last evaluation at the current positions
        self.set_state(network.positions)

    @property
    def precision(self) -> str:
        """The plugin's kernels compute and integrate in double precision on Reference and CPU; on
        a GPU platform, in the Context's ``Precision``."""
        return super().precision if self.on_device else "double"

    def _count(self, values: int, value_bytes: int, times: int = 1) -> None:
        self.host_traffic["calls"] += times
        self.host_traffic["bytes"] += times * values * value_bytes

    def _count_positions(self, times: int = 1) -> None:
        """``times`` downloads of posq (x, y, z, charge; with its correction in mixed precision)."""
        copies = 2 if self.precision == "mixed" else 1
        self._count(4 * self.context.getSystem().getNumParticles(), copies * self._real_bytes(), times)

    def _count_readout(self, times: int = 1) -> None:
        """``times`` downloads of one energy, R areas and R pressures (mixed-precision values)."""
        mixed_bytes = 4 if self.precision == "single" else 8
        for values in (1, self.replicas, self.replicas):
            self._count(values, mixed_bytes, times)

    def _real_bytes(self) -> int:
        return 8 if self.precision == "double" else 4

    def set_state(self, positions: np.ndarray, velocities: np.ndarray | None = None) -> None:
        super().set_state(positions, velocities)
        self._readout = self._evaluated_at = None
        if self.on_device:  # positions (x, y, z, charge) and velocities (vx, vy, vz, 1/m), uploaded
            self._count(4 * self.context.getSystem().getNumParticles(), 2 * self._real_bytes())

    def positions(self) -> np.ndarray:
        """As :meth:`Engine.positions`; on Reference and CPU the same ``getState`` also evaluates the
        force unless a row already did at this step, so that :meth:`areas` and :meth:`pressures`
        need no second call (on the CPU platform each evaluation hands work to its threads)."""
        if self.on_device:
            self._count_positions()
            return super().positions()
        if self._evaluated_at == self.step_count:
            return super().positions()
        state = self.context.getState(getPositions=True, getEnergy=True)
        self._evaluated_at = self.step_count
        return self._shells(state.getPositions(asNumpy=True)._value)

    def _kernel_readout(self) -> tuple[np.ndarray, np.ndarray]:
        """Each replica's area and pressure at the current positions, as the plugin's kernels computed
        them: one force evaluation (its energy comes back) and R areas and R pressures (downloads
        on a GPU platform)."""
        if self._readout is None or self._readout[0] != self.step_count:
            if self._evaluated_at != self.step_count:
                self.context.getState(getEnergy=True)
            areas = np.array(self.force.getShellAreas(self.context))
            pressures = np.array(self.force.getShellPressures(self.context))
            if self.on_device:
                self._count_readout()
            self._readout = (self.step_count, areas, pressures)
        return self._readout[1], self._readout[2]

    def areas(self) -> np.ndarray:
        """Total area A_r of each replica now (Eq. 2), from the plugin's evaluation: (R,) float64, length^2."""
        return self._kernel_readout()[0]

    def pressures(self) -> np.ndarray:
        """p_r of each replica at the current positions (p, or p(A_r) with feedback), from the plugin's
        evaluation: (R,) float64, energy / length^3."""
        return self._kernel_readout()[1]

    def row_values(self, area_vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`areas` and :meth:`pressures`: what the plugin's force computed and applied, on every
        platform (``area_vectors`` is not needed)."""
        return self._kernel_readout()

    def step(self, n_steps: int) -> None:
        self.integrator.step(int(n_steps))
        self.step_count += int(n_steps)

    def _recorder_for(self, request: RowRequest) -> Any:
        """The plugin's ShellRecorder of ``request`` (made once per request): replica r's triangle t
        is the force's triangle r*T + t, its spring s the force's spring r*M + s."""
        if self._recorder is None or self._recorder[0] is not request:
            from openmm_shell import native

            def every_replica(indices: np.ndarray, count: int) -> list[int]:
                return (np.arange(self.replicas)[:, None] * count + indices[None, :]).ravel().tolist()

            bounds = request.bounds
            recorder = native.ShellRecorder(self.force, every_replica(request.triangles, self.network.n_triangles),
                                            every_replica(request.springs, self.network.n_springs), bounds.min_area,
                                            bounds.max_area, bounds.min_pressure, bounds.inversion_margin)
            self._recorder = (request, recorder)
        return self._recorder[1]

    def _rows(self, recorder: Any, request: RowRequest, error: Exception | None = None) -> Rows:
        """The rows ``recorder`` holds, as :class:`Rows` (then forgotten by the recorder)."""
        n, r = recorder.getNumRows(), self.replicas
        rows = Rows(np.array(recorder.getSteps(), np.int64), np.array(recorder.getAreas()).reshape(n, r),
                    np.array(recorder.getPressures()).reshape(n, r), np.array(recorder.getFlags(), bool).reshape(n, r),
                    np.array(recorder.getTriangleAreas()).reshape(n, r, len(request.triangles)),
                    np.array(recorder.getSpringLengths()).reshape(n, r, len(request.springs)), error)
        recorder.clearRows()
        if self.on_device:  # each row downloads the positions, as positions(), and the readout, as areas()
            self._count_positions(n)
            self._count_readout(n)
        return rows

    def row(self, request: RowRequest) -> Rows:
        """One row of the current state, recorded by the plugin (one force evaluation)."""
        recorder = self._recorder_for(request)
        recorder.record(self.context)
        self._evaluated_at = self.step_count
        return self._rows(recorder, request)

    def advance(self, n_steps: int, interval: int, request: RowRequest | None, hook: RowHook | None = None, *,
                origin: int = 0) -> Rows:
        """As :meth:`Engine.advance`. A run's rows (a request, no hook, rows at the multiples of
        ``interval``) are taken in C++ by the plugin's ShellRecorder while it steps (one call), which
        flags a replica as :func:`~openmm_shell.engines.records.flagged_replicas` does or more often (a
        triangle within the bounds' ``inversion_margin`` of edge-on counts as inverted); otherwise
        :meth:`Engine.advance` steps to each row and the recorder takes it (:meth:`row`)."""
        if hook is not None or request is None or origin % interval:
            return super().advance(n_steps, interval, request, hook, origin=origin)
        recorder = self._recorder_for(request)
        try:
            self.step_count += recorder.step(self.context, self.integrator, int(n_steps), int(interval))
        except mm.OpenMMException as exc:
            self.step_count = self.context.getStepCount()
            return self._rows(recorder, request, exc)
        rows = self._rows(recorder, request)
        at_row = len(rows) > 0 and rows.steps[-1] == self.step_count
        self._evaluated_at = self.step_count if at_row else None  # a row evaluates the force at its positions
        return rows

    def counters(self) -> dict[str, Any]:
        traffic = {"host_transfer_calls": self.host_traffic["calls"], "host_transfer_bytes": self.host_traffic["bytes"]}
        return {"excitation_windows": len(self.windows.on), **(traffic if self.on_device else {})}

    def save_state(self) -> dict[str, Any]:
        """The Context checkpoint (positions, velocities, time and step counter, which drives
        the windows; base64) and the step."""
        return {"openmm": base64.b64encode(self.context.createCheckpoint()).decode("ascii"), "step": self.step_count}

    def load_state(self, state: dict[str, Any]) -> None:
        self.context.loadCheckpoint(base64.b64decode(state["openmm"]))
        self.step_count = int(state["step"])
        self.context.setStepCount(self.step_count)
        self._readout = self._evaluated_at = None
