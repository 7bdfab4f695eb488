"""The physics of a shell run in one value: the model's parameters (Eqs. 1, 3 or 8, 12-13 and the
excitations) and those of its integration (Eqs. 5-6, with the thermal noise), which every engine
(:mod:`openmm_shell.engines`) and the tools' bare runs take. A scene builds it in one place
(:meth:`openmm_shell.run.schema.Scene.physics`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from openmm_shell.model.excitations import PAPER_EXCITATION, Excitation
from openmm_shell.model.integrator import PressureFeedback


@dataclass(frozen=True)
class ShellPhysics:
    """What the shells of a run obey, the paper's values by default (Methods).

    Building one refuses, in one line naming the parameter, a mass that is not positive, a
    temperature that is not finite and non-negative and a noise seed that is not an integer
    >= 0; the integrators and forces refuse the values they cannot take themselves.

    Parameters
    ----------
    mass : float
        m of every vertex (paper 1), mass units.
    spring_law : {"cubic", "linear"}
        The cubic law Eq. (8) (paper) or Hooke's law Eq. (3).
    spring_constant : float
        K of every spring (paper 1), energy / length^2.
    friction : float
        zeta (paper 6), mass / time.
    pressure : float
        p of every shell without feedback, Eq. (1) (paper p0 = 0.1), energy / length^3; with
        feedback, the feedback's p0 is the law's.
    feedback : PressureFeedback, optional
        The area-pressure feedback p(A_r) of each shell, Eqs. (12)-(13); None: constant pressure.
    excitation : Excitation
        How an excited spring changes (paper: l_eq -> 0.5 l_eq, K -> K_ex = 10, t_r = 1); when
        each spring is excited is the engine's timelines'.
    dt : float
        Time step Delta of the friction leapfrog, Eqs. (5)-(6) (paper 0.01), time units.
    temperature : float
        kT of the thermal noise, energy units; 0 (paper): athermal.
    noise_seed : int
        Seed of the thermal noise (used when kT > 0).
    """

    mass: float = 1.0
    spring_law: str = "cubic"
    spring_constant: float = 1.0
    friction: float = 6.0
    pressure: float = 0.1
    feedback: PressureFeedback | None = None
    excitation: Excitation = PAPER_EXCITATION
    dt: float = 0.01
    temperature: float = 0.0
    noise_seed: int = 0

    def __post_init__(self) -> None:
        if not self.mass > 0:
            raise ValueError(f"mass must be positive, got {self.mass!r}")
        if not (np.isfinite(self.temperature) and self.temperature >= 0):
            raise ValueError(f"temperature must be finite and non-negative, got {self.temperature!r}")
        if not (isinstance(self.noise_seed, int) and self.noise_seed >= 0):
            raise ValueError(f"noise_seed must be an integer >= 0, got {self.noise_seed!r}")


#: The paper's physics (Methods): m = 1, the cubic law with K = 1, zeta = 6, p0 = 0.1 without
#: feedback, the paper's excitation, Delta = 0.01, athermal.
PAPER_PHYSICS = ShellPhysics()
