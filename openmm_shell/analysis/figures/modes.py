"""Run modes of the figures: how many seeds and replicas and how long each run (:data:`MODES`),
the ensemble scenes and their burn-in."""

from __future__ import annotations

from dataclasses import dataclass

#: Scenes run with several independent excitation schedules (seeds, replicas) for statistics.
ENSEMBLES = ("periodic", "nonperiodic", "feedback-negative", "feedback-positive")
#: Time after the first excitation left out of statistics: about five area decay times (the
#: paper's 6, 3.5 and 33.4), so that the area has forgotten its excitation-free start.
BURN_IN = {"periodic": 30.0, "nonperiodic": 30.0, "feedback-negative": 30.0, "feedback-positive": 200.0}


@dataclass(frozen=True)
class Mode:
    """How long and how many runs a figure set uses.

    Attributes
    ----------
    name : str
    seeds : int
        Runs (run.seed = 1..seeds) per ensemble scene.
    replicas : int
        run.replicas of each ensemble run: shells in one Context, each with its own excitation
        schedule (:func:`~openmm_shell.run.schedules.replica_seeds`), on the native engine when
        above 1. The ``seeds * replicas`` timelines are the independent runs of the error bars.
    intervals : dict
        Ensemble scene name -> output.interval, time units (a scene not named: its own, 0.1). The
        two scenes of Fig. 3 (and of Fig. 4) share one interval: their C_AA share a lag grid.
    durations : dict
        Ensemble scene name -> run.duration (of each replica), time units.
    single_classes : int
        Single-excitation runs per scene: one spring of each of the first ``single_classes``
        rest-length classes (all springs of a class are equivalent by the icosahedral symmetry).
    single_duration, single_equilibrate : float
        run.duration and run.equilibrate of single-excitation runs, time units (the longer
        equilibration makes the p0 = 0.05 and m = 2 steady states exact to 1e-5).
    movie_frames : int
        Frames of movie M1 (0.2 time units apart).
    why : str
        Why these lengths suffice, for the report.
    """

    name: str
    seeds: int
    replicas: int
    intervals: dict[str, float]
    durations: dict[str, float]
    single_classes: int
    single_duration: float
    single_equilibrate: float
    movie_frames: int
    why: str


#: The figure modes by name: smoke (tests), quick and full (Mode.why says what each is for).
MODES = {
    "smoke": Mode("smoke", 2, 2, {}, dict.fromkeys(ENSEMBLES, 60.0), 2, 8.0, 100.0, 4,
                  "Tiny runs that exercise the code (tests); the numbers mean nothing."),
    "quick": Mode("quick", 3, 1, {}, {"periodic": 500.0, "nonperiodic": 1200.0, "feedback-negative": 600.0,
                                        "feedback-positive": 2000.0}, 4, 20.0, 200.0, 30,
                  "Each run lasts about 170-200 area decay times (60 for positive feedback, whose decay "
                  "time is 33.4): the auto-correlation near its decay time then has a statistical error "
                  "of about sqrt(tau_c/T), 7-13 % per run, and the spread over seeds is the error bar. "
                  "About 3-5 minutes on 2 cores."),
    "full": Mode("full", 1, 100, {"periodic": 0.5, "nonperiodic": 0.5, "feedback-negative": 0.25,
                                  "feedback-positive": 0.25}, dict.fromkeys(ENSEMBLES, 9000.0), 4, 30.0, 200.0, 300,
                 "The paper's 9e5 time units per scene, as 100 replicas of 9000 time units in one run (each "
                 "replica its own excitation schedule, all stepped together on the native engine). A replica "
                 "lasts 1500-2600 area decay times (270 for positive feedback, whose decay time is 33.4): the "
                 "error of the auto-correlation near its decay time, about sqrt(tau_c/T), is 2-6 % per replica, "
                 "and the spread over the 100 replicas is the error bar. Logged every 0.5 time units (0.25 with "
                 "feedback, whose decay time is 3.5) instead of 0.1, so that a scene has 1.8-3.6 million rows, not "
                 "9 million: a 12th-14th of the decay time, at which the fitted decay time is about 2 % above its "
                 "value for dense sampling (negative feedback, the same 20 replicas of 900 time units fitted at "
                 "several intervals: 3.96 every 0.1, 4.00 every 0.2, 4.13 every 0.5)."),
}
