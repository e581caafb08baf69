"""Statistics over seeds on scripted numbers: IQM, bootstrap intervals, probability of improvement."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_pushgrasp.experiments.stats import (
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


def test_mean_curve_band_over_runs():
    grid = np.array([0, 5, 10, 20])
    curves = [(np.array([5, 10]), np.array([0.2, 0.2])), (np.array([5, 10]), np.array([0.4, 0.4]))]
    mean, low, high = mean_curve_band(curves, grid, reps=4000)
    assert np.isnan(mean[0]) and mean[1:] == pytest.approx([0.3, 0.3, 0.3])  # carried forward to step 20
    assert low[1:] == pytest.approx([0.2] * 3) and high[1:] == pytest.approx([0.4] * 3)


def test_bad_scores_are_named():
    with pytest.raises(ValueError, match="scores of 'x' must be a finite"):
        interval_estimates({"x": np.array([np.nan])})
