"""The paper's friction leapfrog (Eqs. 5-6) as an OpenMM ``CustomIntegrator``, with optional
on-device area-pressure feedback (Eqs. 12-13)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import openmm as mm

from openmm_shell.model.forces import AREA_GROUP, DYNAMICS_GROUP, PRESSURE

#: Feedback gain g in p = p0 (1 + g (A - A0) / (Amax - A0)): Eq. (12) negative, Eq. (13) positive.
#: "none" holds p = p0 (used while equilibrating before the feedback starts at t = 0).
FEEDBACK_GAINS = {"negative": -1.0, "positive": 1.0, "none": 0.0}


@dataclass(frozen=True)
class PressureFeedback:
    """Area-pressure coupling p(A) = p0 (1 -/+ (A - A0) / (Amax - A0)), Eqs. (12)-(13).

    Parameters
    ----------
    mode : {"negative", "positive", "none"}
        "negative" (Eq. 12): pressure falls as the area grows; "positive" (Eq. 13): it rises;
        "none": p = p0 whatever the area.
    p0 : float
        Pressure at A = A0 (paper 0.1), energy / length^3.
    A0 : float
        Reference area (paper 651.36, the steady area at p0), length^2.
    Amax : float
        Area scale (paper 1100); must exceed A0.
    """

    mode: str
    p0: float
    A0: float
    Amax: float

    def __post_init__(self) -> None:
        if self.mode not in FEEDBACK_GAINS:
            raise ValueError(f"feedback mode must be one of {sorted(FEEDBACK_GAINS)}, got {self.mode!r}")
        if not self.Amax > self.A0:
            raise ValueError(f"feedback needs Amax > A0, got Amax={self.Amax!r} <= A0={self.A0!r}")

    @property
    def gain(self) -> float:
        """g = -1 (negative) or +1 (positive)."""
        return FEEDBACK_GAINS[self.mode]

    def pressure(self, area: float | np.ndarray) -> float | np.ndarray:
        """p(A) of Eq. (12)/(13) for an area (or an array of areas)."""
        return self.p0 * (1.0 + self.gain * (area - self.A0) / (self.Amax - self.A0))


#: The largest seed a noise generator takes: OpenMM's ``setRandomNumberSeed`` a 32-bit int (0 draws
#: a seed of its own, so the seeds given start at 1), the native integrator's ``setNoiseSeed`` a 64-bit one.
OPENMM_SEED_LIMIT, NATIVE_SEED_LIMIT = 2**31 - 1, 2**63 - 1


def largest_noise_seed(limit: int = OPENMM_SEED_LIMIT) -> int:
    """The largest noise seed that :func:`openmm_seed` maps to a generator seed of at most ``limit`` on
    both streams: 2^30 - 2 for OpenMM's generators, 2^62 - 2 for the native integrator's."""
    return (limit - 2) // 2


def openmm_seed(noise_seed: int, stream: int = 0, limit: int = OPENMM_SEED_LIMIT) -> int:
    """The generator seed of a noise seed and a stream (0: the run, 1: its equilibration, so that the run
    does not replay the noise it was equilibrated with): 2 noise_seed + stream + 1, one to one, in
    [1, ``limit``] for noise seeds 0 .. :func:`largest_noise_seed` (``limit``). A larger noise seed is
    refused: folding it into the range would give two seeds the same noise."""
    largest = largest_noise_seed(limit)
    if not (isinstance(noise_seed, int) and 0 <= noise_seed <= largest):
        raise ValueError(f"noise_seed must be an integer in 0..{largest}, got {noise_seed!r}")
    return 2 * noise_seed + stream + 1


class FrictionLeapfrogIntegrator(mm.CustomIntegrator):
    """Friction leapfrog of Eqs. (5)-(6) for m dv/dt = -zeta v + F.

    Each step, with gamma = zeta / m per particle::

        v <- exp(-gamma dt) v + exp(-gamma dt / 2) dt F(x) / m      (Eq. 5)
        x <- x + dt v                                               (Eq. 6)

    With a temperature kT > 0 the velocity step is the exact Ornstein-Uhlenbeck step::

        v <- exp(-gamma dt) v + exp(-gamma dt / 2) dt F(x) / m + sqrt(kT / m (1 - exp(-2 gamma dt))) xi

    with xi OpenMM's per-DOF ``gaussian``, seeded by ``noise_seed`` (``setRandomNumberSeed`` of
    :func:`openmm_seed`; the Reference platform's checkpoints hold its state). Per-DOF variable
    ``thermal`` (1) multiplies the noise (0 holds a DOF athermal). kT = 0 adds nothing.

    OpenMM's ``v`` is the half-step velocity v((n - 1/2) dt). F is the force of group
    :data:`~openmm_shell.model.forces.DYNAMICS_GROUP` (``f0``). With ``feedback``, each step first
    sets the pressure parameter from the current area read-out (``energy1``, the force of
    :func:`~openmm_shell.model.forces.area_force`), so the force at x(n dt) uses p(A(n dt)).

    Parameters
    ----------
    dt : float
        Time step Delta (paper 0.01), time units (ps).
    friction : float
        zeta (paper 6), mass / time. Zero gives undamped leapfrog.
    feedback : PressureFeedback, optional
        On-device area-pressure feedback; the System then needs the area read-out.
    temperature : float
        kT (energy units, kJ/mol), >= 0; 0 is the paper's athermal dynamics.
    noise_seed : int
        Seed of the thermal noise, >= 0 (used only when kT > 0).
    """

    def __init__(self, dt: float = 0.01, friction: float = 6.0, feedback: PressureFeedback | None = None,
                 temperature: float = 0.0, noise_seed: int = 0) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive, got {dt!r}")
        if not (math.isfinite(friction) and friction >= 0):
            raise ValueError(f"friction must be non-negative, got {friction!r}")
        if not (math.isfinite(temperature) and temperature >= 0):
            raise ValueError(f"temperature must be finite and non-negative, got {temperature!r}")
        super().__init__(dt)
        self._feedback = feedback
        self.addGlobalVariable("friction", friction)
        if feedback is not None:
            # Eqs. (12)-(13): pressure from the area at the current positions.
            self.addGlobalVariable("feedback_p0", feedback.p0)
            self.addGlobalVariable("feedback_gain", feedback.gain)
            self.addGlobalVariable("feedback_A0", feedback.A0)
            self.addGlobalVariable("feedback_Amax", feedback.Amax)
            self.addComputeGlobal(PRESSURE, f"feedback_p0*(1+feedback_gain*(energy{AREA_GROUP}-feedback_A0)"
                                            "/(feedback_Amax-feedback_A0))")
        # Eq. (5): damped kick with the force at x(n dt). A huge friction makes both exponentials
        # underflow to 0 (the overdamped limit: nothing moves), never NaN.
        kick = f"exp(-friction*dt/m)*v + exp(-0.5*friction*dt/m)*dt*f{DYNAMICS_GROUP}/m"
        self.temperature = float(temperature)
        if temperature > 0:
            self.addGlobalVariable("kT", temperature)
            self.addPerDofVariable("thermal", 1.0)
            self.setRandomNumberSeed(openmm_seed(noise_seed))
            kick += " + thermal*sqrt(kT/m*(1-exp(-2*friction*dt/m)))*gaussian"
        self.addComputePerDof("v", kick)
        # Eq. (6): drift.
        self.addComputePerDof("x", "x + dt*v")

    def getFriction(self) -> float:
        """zeta, mass / time."""
        return self.getGlobalVariableByName("friction")

    def setFeedback(self, feedback: PressureFeedback) -> None:
        """Change the feedback's p0, gain, A0 and Amax (of an integrator built with feedback).
        The change takes effect in a Context from the next step."""
        if self._feedback is None:
            raise ValueError("this integrator was built without feedback")
        for name, value in (("p0", feedback.p0), ("gain", feedback.gain), ("A0", feedback.A0),
                            ("Amax", feedback.Amax)):
            self.setGlobalVariableByName(f"feedback_{name}", value)
        self._feedback = feedback

    def getFeedback(self) -> PressureFeedback | None:
        """The area-pressure feedback, or None."""
        return self._feedback
