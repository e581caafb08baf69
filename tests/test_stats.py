"""Statistics over seeds on scripted numbers: IQM, bootstrap intervals, probability of improvement."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_pushgrasp.experiments.stats import (
    call_improvement,
    format_interval,
    interval_estimates,
    mean_curve_band,
    probabilities_of_improvement,
)


def test_iqm_and_its_interval_on_known_scores():
    scores = {"four": np.array([0.1, 0.2, 0.3, 0.4]), "flat": np.full((5, 2), 0.5), "coin": np.array([0.0, 0.0, 1.0, 1.0])}
    result = interval_estimates(scores, reps=4000)
    assert result["four"][0] == pytest.approx(0.25)  # the middle half: mean of 0.2 and 0.3
    assert 0.1 <= result["four"][1] < 0.25 < result["four"][2] <= 0.4
    assert result["flat"] == pytest.approx((0.5, 0.5, 0.5))
    # Four runs of 0 or 1: a resample of four zeros (or ones) has probability 1/16 > 2.5 %,
    # so the 95 % percentile interval reaches exactly 0 and 1.
    assert result["coin"] == pytest.approx((0.5, 0.0, 1.0))
    assert format_interval(result["four"]).startswith("25.0 % [")


def test_probability_of_improvement_for_the_paper_comparisons():
    scores = {"PushGrasp-v0": np.ones((3, 2)), "GraspOnly-v0": np.zeros((3, 2)), "PushGraspSingleView-v0": np.ones((3, 2))}
    result = probabilities_of_improvement(scores, reps=500)
    assert set(result) == {"push + grasp > grasp only", "dual > single view"}  # single reward has no scores
    assert result["push + grasp > grasp only"] == pytest.approx((1.0, 1.0, 1.0))
    assert result["dual > single view"] == pytest.approx((0.5, 0.5, 0.5))  # ties count half


def test_probability_of_improvement_for_the_projects_method():
    scores = {"PushGraspGain-v0": np.array([[0.9, 0.8], [0.7, 0.9]]), "PushGrasp-v0": np.array([[0.8, 0.8], [0.1, 0.2]]),
              "GraspOnly-v0": np.full((2, 2), 0.95)}
    result = probabilities_of_improvement(scores, reps=500)
    assert set(result) == {"project's method > PushGrasp-v0", "project's method > grasp only", "push + grasp > grasp only"}
    # per family the share of (run, other run) pairs won, ties half: 3 of 4, then 3.5 of 4; averaged over families
    assert result["project's method > PushGrasp-v0"][0] == pytest.approx(((1 + 1 + 0 + 1) / 4 + (0.5 + 1 + 1 + 1) / 4) / 2)
    assert result["project's method > grasp only"] == pytest.approx((0.0, 0.0, 0.0))


def test_mean_curve_band_over_runs():
    grid = np.array([0, 5, 10, 20])
    curves = [(np.array([5, 10]), np.array([0.2, 0.2])), (np.array([5, 10]), np.array([0.4, 0.4]))]
    mean, low, high = mean_curve_band(curves, grid, reps=4000)
    assert np.isnan(mean[0]) and mean[1:] == pytest.approx([0.3, 0.3, 0.3])  # carried forward to step 20
    assert low[1:] == pytest.approx([0.2] * 3) and high[1:] == pytest.approx([0.4] * 3)


def test_bad_scores_are_named():
    with pytest.raises(ValueError, match="scores of 'x' must be a finite"):
        interval_estimates({"x": np.array([np.nan])})


def test_intervals_are_reproducible_and_independent_of_the_other_methods():
    rng = np.random.default_rng(1)
    scores = {"a": rng.uniform(size=(3, 4)), "b": rng.uniform(size=(2, 4))}
    first = interval_estimates(scores, reps=500)
    assert interval_estimates(scores, reps=500) == first  # rliable draws from NumPy's global generator
    assert interval_estimates({"a": scores["a"]}, reps=500)["a"] == first["a"]
    assert interval_estimates(scores, reps=500, seed=1)["a"] != first["a"]
    state = np.random.get_state()[1].copy()
    pair = {"PushGrasp-v0": scores["a"], "GraspOnly-v0": rng.uniform(size=(3, 4))}
    assert probabilities_of_improvement(pair, reps=500) == probabilities_of_improvement(pair, reps=500)
    assert (np.random.get_state()[1] == state).all()  # the global generator is put back


def test_an_improvement_is_called_only_when_its_interval_leaves_one_half():
    assert call_improvement((0.8, 0.6, 0.95), runs=3) == "holds"
    assert call_improvement((0.2, 0.05, 0.4), runs=3) == "reversed"
    # the half towards 0.5 is 0.2 wide, the effect 0.1: the width must halve, so 4 times the seeds
    assert call_improvement((0.6, 0.4, 0.8), runs=3) == "not called: about 12 seeds per method would call it at this effect"
    assert call_improvement((0.4, 0.2, 0.6), runs=5).startswith("not called: about 20 seeds")
    assert call_improvement((0.5, 0.3, 0.7), runs=3).startswith("not called: no difference in 3 seeds")
    assert call_improvement((1.0, 1.0, 1.0), runs=1).startswith("not called: 1 run of one method")
    # two runs: an interval, but too few resamples to call on
    assert call_improvement((0.9, 0.7, 1.0), runs=2) == \
        "not called yet: holds on 2 runs of one method, a call needs 3 of each"
    assert call_improvement((0.1, 0.0, 0.3), runs=2).startswith("not called yet: reversed on 2 runs")
    assert call_improvement((0.55, 0.45, 0.65), runs=2).startswith("not called: about 8 seeds")
