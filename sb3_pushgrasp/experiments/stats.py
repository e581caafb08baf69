"""Statistics over seeds: interquartile mean with stratified-bootstrap 95 % intervals (rliable),
probability of improvement, and mean curves with bootstrap bands.

Scores of a method are a ``(runs, tasks)`` array: one row per seed, one column per scene family
(random, covering, ...). rliable (Agarwal et al., 2021) resamples runs within each task; with a
single run an interval is that run's value on both sides.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["COMPARISONS", "PAPER_COMPARISONS", "PROJECT_COMPARISONS", "call_improvement", "format_interval",
           "interval_estimates", "mean_curve_band", "probabilities_of_improvement"]

# The paper's three claims: (better method, compared with)
PAPER_COMPARISONS = (
    ("PushGrasp-v0", "PushGraspSingleReward-v0", "piecewise > single reward"),
    ("PushGrasp-v0", "PushGraspSingleView-v0", "dual > single view"),
    ("PushGrasp-v0", "GraspOnly-v0", "push + grasp > grasp only"),
)
# The project's method against the paper's method and against grasping alone
PROJECT_COMPARISONS = (
    ("PushGraspGain-v0", "PushGrasp-v0", "project's method > PushGrasp-v0"),
    ("PushGraspGain-v0", "GraspOnly-v0", "project's method > grasp only"),
)
COMPARISONS = PAPER_COMPARISONS + PROJECT_COMPARISONS
DEFAULT_REPS = 2000  # bootstrap resamples: 95 % bounds stable to about 0.01 on scores in [0, 1]
MIN_RUNS_TO_CALL = 3  # runs of each method before an interval calls a comparison


def _bootstrap(library: Any, scores: Any, func: Any, seed: int, **kwargs: Any) -> tuple[Any, Any]:
    """rliable's ``get_interval_estimates``, reproducible: its stratified bootstrap draws from
    NumPy's global generator whatever ``random_state`` says, so that generator is seeded with
    ``seed`` for the call and put back afterwards. Without arch's notice that ``random_state`` is
    deprecated."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
            return library.get_interval_estimates(scores, func, random_state=np.random.RandomState(seed), **kwargs)
    finally:
        np.random.set_state(saved)


def _rliable() -> tuple[Any, Any]:
    try:
        from rliable import library, metrics
    except ImportError as error:
        raise ValueError(f"statistics need rliable ({error}): pip install 'sb3-pushgrasp[stats]'") from None
    return library, metrics


def _check(scores: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    checked = {}
    for name, values in scores.items():
        array = np.asarray(values, dtype=np.float64)
        if array.ndim == 1:
            array = array[:, None]
        if array.ndim != 2 or array.shape[0] < 1 or array.shape[1] < 1 or not np.isfinite(array).all():
            raise ValueError(f"scores of {name!r} must be a finite (runs, tasks) array, got shape {np.shape(values)}")
        checked[name] = array
    return checked


def interval_estimates(scores: Mapping[str, np.ndarray], reps: int = DEFAULT_REPS, seed: int = 0,
                       confidence: float = 0.95) -> dict[str, tuple[float, float, float]]:
    """``{method: (IQM, low, high)}``: the interquartile mean over every run and task, and its
    stratified-bootstrap ``confidence`` interval (percentile method, runs resampled per task); the
    same scores and ``seed`` give the same interval, whatever other methods are passed."""
    library, metrics = _rliable()
    results = {}
    for name, array in _check(scores).items():  # one bootstrap each: a method's interval ignores the others
        estimates, intervals = _bootstrap(library, {name: array}, lambda x: np.array([metrics.aggregate_iqm(x)]), seed,
                                          reps=reps, confidence_interval_size=confidence)
        results[name] = (float(estimates[name][0]), float(intervals[name][0, 0]), float(intervals[name][1, 0]))
    return results


def probabilities_of_improvement(scores: Mapping[str, np.ndarray], pairs: tuple[tuple[str, str, str], ...] = COMPARISONS,
                                 reps: int = DEFAULT_REPS, seed: int = 0) -> dict[str, tuple[float, float, float]]:
    """``{label: (P(X > Y), low, high)}`` for each ``(X, Y, label)`` whose methods both have scores:
    the chance that a run of X beats a run of Y on a task (ties count half), with a bootstrap interval."""
    library, metrics = _rliable()
    checked = _check(scores)
    results = {}
    for better, other, label in pairs:
        if better not in checked or other not in checked:
            continue
        pair = {label: (checked[better], checked[other])}
        estimate, interval = _bootstrap(library, pair, metrics.probability_of_improvement, seed, reps=reps)
        bounds = np.asarray(interval[label]).reshape(-1)
        results[label] = (float(estimate[label]), float(bounds[0]), float(bounds[1]))
    return results


def call_improvement(estimate: tuple[float, float, float], runs: int) -> str:
    """Whether a probability of improvement ``(P, low, high)`` over ``runs`` seeds of the method with
    fewer calls its comparison: ``"holds"`` (interval above 0.5), ``"reversed"`` (below), or, where
    it straddles 0.5, how many seeds per method would call it if the effect stayed as measured (the
    interval's half towards 0.5 shrinks as 1/sqrt(seeds)). Fewer than 2 runs give no interval (one
    point); 2 runs give one but call nothing (a bootstrap over 2 runs has 3 distinct resamples):
    a call needs :data:`MIN_RUNS_TO_CALL` of each."""
    value, low, high = estimate
    if runs < 2:
        return f"not called: {runs} run of one method, an interval needs 2 or more of each"
    side = "holds" if low > 0.5 else "reversed" if high < 0.5 else None
    if side is not None:
        return side if runs >= MIN_RUNS_TO_CALL else \
            f"not called yet: {side} on {runs} runs of one method, a call needs {MIN_RUNS_TO_CALL} of each"
    effect = abs(value - 0.5)
    if effect < 1e-9:
        return f"not called: no difference in {runs} seeds, more seeds would not call it at this effect"
    spread = value - low if value > 0.5 else high - value
    needed = int(np.ceil(runs * (spread / effect) ** 2 - 1e-9))  # less float noise
    return f"not called: about {max(needed, runs + 1, MIN_RUNS_TO_CALL)} seeds per method would call it at this effect"


def mean_curve_band(curves: list[tuple[np.ndarray, np.ndarray]], grid: np.ndarray, reps: int = DEFAULT_REPS,
                    seed: int = 0, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over runs of curves ``(steps, values)`` read on ``grid`` (each run's last value
    carried forward, NaN before its first point), with a bootstrap ``confidence`` band over runs.

    :return: ``(mean, low, high)``, each shaped like ``grid``.
    """
    if not curves:
        raise ValueError("mean_curve_band needs at least one curve")
    table = np.full((len(curves), len(grid)), np.nan)
    for row, (steps, values) in enumerate(curves):
        if len(steps):
            index = np.searchsorted(steps, grid, side="right") - 1
            table[row] = np.where(index >= 0, np.asarray(values)[np.clip(index, 0, None)], np.nan)
    rng = np.random.default_rng(seed)
    picks = rng.integers(len(curves), size=(reps, len(curves)))
    with warnings.catch_warnings():  # all-NaN columns (no run reached a step yet) stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(table, axis=0)
        resampled = np.nanmean(table[picks], axis=1)  # (reps, grid)
        tail = (1 - confidence) / 2 * 100
        low, high = np.nanpercentile(resampled, [tail, 100 - tail], axis=0)
    return mean, low, high


def format_interval(estimate: tuple[float, float, float], percent: bool = True) -> str:
    """``83.5 % [79.0, 88.1]`` (or plain numbers)."""
    value, low, high = estimate
    if percent:
        return f"{100 * value:.1f} % [{100 * low:.1f}, {100 * high:.1f}]"
    return f"{value:.3f} [{low:.3f}, {high:.3f}]"
