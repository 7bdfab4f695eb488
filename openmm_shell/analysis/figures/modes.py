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
    interval : float or None
        output.interval of the ensemble runs, time units (None: the scene's, 0.1).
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
    interval: float | None
    durations: dict[str, float]
    single_classes: int
    single_duration: float
    single_equilibrate: float
    movie_frames: int
    why: str


#: The figure modes by name: smoke (tests), quick and full (Mode.why says what each is for).
MODES = {
    "smoke": Mode("smoke", 2, 2, None, dict.fromkeys(ENSEMBLES, 60.0), 2, 8.0, 100.0, 4,
                  "Tiny runs that exercise the code (tests); the numbers mean nothing."),
    "quick": Mode("quick", 3, 1, None, {"periodic": 500.0, "nonperiodic": 1200.0, "feedback-negative": 600.0,
                                        "feedback-positive": 2000.0}, 4, 20.0, 200.0, 30,
                  "Each run lasts about 170-200 area decay times (60 for positive feedback, whose decay "
                  "time is 33.4): the auto-correlation near its decay time then has a statistical error "
                  "of about sqrt(tau_c/T), 7-13 % per run, and the spread over seeds is the error bar. "
                  "About 3-5 minutes on 2 cores."),
    "full": Mode("full", 1, 100, 0.5, dict.fromkeys(ENSEMBLES, 9000.0), 4, 30.0, 200.0, 300,
                 "The paper's 9e5 time units per scene, as 100 replicas of 9000 time units in one run (each "
                 "replica its own excitation schedule, all stepped together on the native engine). A replica "
                 "lasts 1500-2600 area decay times (270 for positive feedback, whose decay time is 33.4): the "
                 "error of the auto-correlation near its decay time, about sqrt(tau_c/T), is 2-6 % per replica, "
                 "and the spread over the 100 replicas is the error bar. Logged every 0.5 time units (7 samples "
                 "within the shortest decay time, 3.5; every 0.1 would make 9e6 rows per scene)."),
}
