"""Long statistical checks against the paper's decay times, Reference platform, double
precision, on the default engine. With the native plugin built they take about a minute and
run in the default suite (so CI fails when a decay time leaves its band); without it they run on
the Custom* engines, about 6 minutes, and are marked slow (`python -m pytest -q -m slow`).

Measured with these settings (10^4 time units after 100 of equilibration, seed 1, tau from five
independent segments): non-periodic 6.25 +- 0.25 (paper 6), negative feedback 3.84 +- 0.08
(paper 3.5), positive feedback 30.5 +- 3.0 (paper 33.4).
"""

from __future__ import annotations

import numpy as np
import pytest

from openmm_shell import native
from openmm_shell.analysis.statistics import decay_time_with_error
from openmm_shell.run.runner import run_scene

#: Without the plugin the checks take about 6 minutes on the Custom* engines: marked slow, with the
#: reason (the run's header says it too, tests/conftest.py; .ci/run then runs them as a step of their own).
pytestmark = [] if native.AVAILABLE else [pytest.mark.slow(reason=f"no native plugin: {native.UNAVAILABLE_REASON}")]
DURATION = 10_000.0
SAMPLE = 0.1


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """scene name -> area.csv rows, each scene run once for the module."""
    cache = {}

    def rows(scene: str) -> np.ndarray:
        if scene not in cache:
            out = tmp_path_factory.mktemp(scene)
            summary = run_scene(scene, out, [f"run.duration={DURATION!r}", "integrator.platform=\"Reference\""],
                                progress=False)
            assert summary["status"] == "completed"
            cache[scene] = np.genfromtxt(out / "area.csv", delimiter=",", names=True)
        return cache[scene]

    return rows


def normalised_area(rows: np.ndarray) -> np.ndarray:
    return rows["area"] / rows["area"][0]


@pytest.mark.parametrize(("scene", "paper_tau", "max_lag"), [("nonperiodic", 6.0, 2000),
                                                             ("feedback-negative", 3.5, 2000),
                                                             ("feedback-positive", 33.4, 3000)])
def test_area_decay_time_within_25_percent_of_paper(scene, paper_tau, max_lag, runs):
    area = normalised_area(runs(scene))
    fit, taus = decay_time_with_error(list(np.array_split(area, 5)), SAMPLE, max_lag=max_lag)
    assert abs(fit.tau - paper_tau) < 0.25 * paper_tau, (fit, taus)
    assert fit.stderr < 0.15 * fit.tau  # long enough for the comparison to mean something


def test_positive_feedback_lowers_and_broadens_the_area(runs):
    negative = normalised_area(runs("feedback-negative"))
    positive = normalised_area(runs("feedback-positive"))
    assert positive.mean() < negative.mean() - 0.05  # measured 0.849 vs 0.979
    assert positive.std() > 2 * negative.std()  # measured 0.0121 vs 0.0046
    assert runs("feedback-positive")["pressure"].min() > 0  # Amax = 1100 keeps p positive (measured min 0.072)
