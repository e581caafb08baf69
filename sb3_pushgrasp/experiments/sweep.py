"""``sb3-pushgrasp sweep``: methods x seeds on Ray, evaluated per scene family, aggregated over seeds.

Each run is a Ray task that calls :func:`~sb3_pushgrasp.experiments.train.train` (the code path
of ``sb3-pushgrasp train``) into ``<log_dir>/<env id>/seed_<s>``, then evaluates the model on
each scene family. A finished run of the same env, profile and budget is reused, a checkpointed
one resumed; a run that fails is reported with its error while the others go on; Ctrl-C cancels
the tasks, and every run resumes from its last checkpoint on the next call.

Without ``address`` the sweep starts a local Ray with the machine's cores, one run per
``cpus_per_run`` cores (each run's torch uses that many threads); ``address="auto"`` or
``"ray://host:port"`` joins a running cluster. The table gives, per method and metric, the
interquartile mean over seeds and families with its stratified-bootstrap 95 % interval
(:mod:`~sb3_pushgrasp.experiments.stats`), and the probability of improvement for the paper's
three comparisons and for the project's method over ``PushGrasp-v0`` and ``GraspOnly-v0``
(:data:`~sb3_pushgrasp.experiments.stats.COMPARISONS`).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sb3_pushgrasp.experiments.paths import same_file_path

__all__ = ["RunSpec", "episodes_per_scene", "finished_evaluation", "format_sweep", "report", "run_budget", "run_one",
           "sweep"]

METRICS = ("grasp_success", "completion", "action_efficiency")
MAX_POLLS = 1_000_000  # the driver's wait loop is bounded in polls (at 30 s each: about a year)


@dataclass
class RunSpec:
    """One run of a sweep: what to train, where, and how to evaluate it."""

    env_id: str
    seed: int
    log_dir: str
    timesteps: int | None
    profile: str
    config_path: str | None
    episodes: int
    scenarios: tuple[str, ...]
    threads: int
    env_overrides: dict[str, Any] = field(default_factory=dict)
    policy_overrides: dict[str, Any] = field(default_factory=dict)
    algorithm_overrides: dict[str, Any] = field(default_factory=dict)


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Train (or reuse, or resume) one run and evaluate it on every scene family; runs in a Ray worker."""
    import torch

    from sb3_pushgrasp.allocator import keep_heap
    from sb3_pushgrasp.experiments.ablation import train_or_reuse
    from sb3_pushgrasp.experiments.config import default_config_path, load_config
    from sb3_pushgrasp.experiments.evaluate import evaluate
    from sb3_pushgrasp.experiments.train import resolve_profile

    torch.set_num_threads(spec.threads)
    keep_heap()
    profile = resolve_profile(spec.profile)
    config = spec.config_path or str(default_config_path(profile))
    budget = int(spec.timesteps if spec.timesteps is not None else load_config(config, spec.env_id).n_timesteps)
    model_path = train_or_reuse(spec.env_id, config, profile, budget, spec.seed, spec.log_dir, spec.env_overrides,
                                spec.policy_overrides, spec.algorithm_overrides, progress_seconds=None)
    evaluations = {}
    for scenario in spec.scenarios:
        output = _evaluation_path(spec.log_dir, scenario)
        episodes = episodes_per_scene(scenario, spec.episodes)
        summary = finished_evaluation(output, model_path, spec.seed, episodes)
        if summary is None:
            summary = evaluate(model_path, spec.env_id, scenario, episodes, spec.seed, output, spec.env_overrides)
        evaluations[scenario] = _kept(summary)
    return {"env_id": spec.env_id, "seed": spec.seed, "log_dir": spec.log_dir, "evaluations": evaluations}


def _evaluation_path(run_dir: str, scenario: str) -> str:
    return os.path.join(run_dir, f"evaluation_{scenario}.json")


def _kept(summary: dict[str, Any]) -> dict[str, Any]:
    """The part of an evaluation summary that the sweep's tables use."""
    return {key: summary[key] for key in (*METRICS, "episodes", "actions_per_episode")}


def episodes_per_scene(scenario: str, episodes: int) -> int:
    """Episodes per scene file so that a family gets at least ``episodes`` in all: the challenging
    suite plays each of its files this many times (12 files, 50 episodes: 5 each, 60 in all)."""
    from sb3_pushgrasp.sim.scene_families import scene_family

    files = scene_family(scenario).files()
    return max(1, -(-episodes // len(files))) if files else episodes


def finished_evaluation(output: str, model_path: str, seed: int, episodes: int) -> dict[str, Any] | None:
    """The summary in ``output`` if it evaluated this very model file (written after it) on the
    same seed with at least ``episodes`` episodes per scene, through the failure memory; else None
    (evaluate again)."""
    if not os.path.isfile(output) or os.path.getmtime(output) < os.path.getmtime(model_path):
        return None
    try:
        with open(output, encoding="utf-8") as handle:
            summary = json.load(handle)
    except (OSError, ValueError):
        return None
    per_scene = [summary.get("episodes", 0)] if "per_file" not in summary else \
        [entry.get("episodes", 0) for entry in summary["per_file"].values()]
    same_model = same_file_path(summary.get("model"), model_path) and summary.get("seed") == seed
    same_protocol = (summary.get("failure_memory") is True  # evaluations before the memory (docs/design.md §9) are redone
                     and all(summary.get(key) is None for key in ("push_after_failed_grasps", "memory_pushes", "memory_grasps")))
    return summary if same_model and same_protocol and min(per_scene, default=0) >= episodes else None


def _progress(spec: RunSpec, started: float, total: int | None) -> str:
    """``PushGrasp-v0 seed 1: 420/3000 steps, rolling success 54 %, ETA 31m`` from the run folder."""
    from sb3_pushgrasp.callbacks.progress import format_duration
    from sb3_pushgrasp.experiments.plot import grasp_curve, read_actions

    try:
        rows = read_actions(spec.log_dir)
    except ValueError:
        return f"{spec.env_id} seed {spec.seed}: starting"
    done = int(rows[-1]["step"]) if rows else 0
    _, rate = grasp_curve(rows, 200)
    parts = [f"{spec.env_id} seed {spec.seed}: {done}" + (f"/{total}" if total else "") + " steps"]
    if len(rate):
        parts.append(f"rolling success {rate[-1]:.0%}")
    elapsed = time.monotonic() - started
    if total and 0 < done < total and elapsed > 0:
        parts.append(f"ETA {format_duration((total - done) * elapsed / done)}")
    return ", ".join(parts)


def _start_ray(address: str | None, num_cpus: int | None) -> Any:
    try:
        import ray
    except ImportError:
        raise ValueError("sweep needs Ray: pip install 'sb3-pushgrasp[sweep]'") from None
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=num_cpus or os.cpu_count() or 1, include_dashboard=False, log_to_driver=False)
    return ray


def sweep(methods: Sequence[str], seeds: Sequence[int], log_dir: str = os.path.join("runs", "sweep"),
          timesteps: int | None = None, profile: str = "auto", config_path: str | None = None, episodes: int = 50,
          scenarios: Sequence[str] = ("random",), cpus_per_run: int = 1, num_cpus: int | None = None,
          address: str | None = None, progress_seconds: float = 30.0, env_overrides: dict[str, Any] | None = None,
          policy_overrides: dict[str, Any] | None = None, algorithm_overrides: dict[str, Any] | None = None,
          reps: int = 2000) -> dict[str, Any]:
    """Run the grid on Ray, write ``sweep.json``, ``sweep.md`` and ``sweep.png`` into ``log_dir``.

    :return: ``{"runs": [...], "failed": [...], "table": {...}, "improvement": {...}}``.
    """
    if not methods or not seeds:
        raise ValueError("sweep needs at least one method and one seed")
    if episodes < 1 or cpus_per_run < 1:
        raise ValueError(f"episodes and cpus_per_run must be >= 1, got {episodes} and {cpus_per_run}")
    specs = [RunSpec(env_id, int(seed), os.path.join(log_dir, env_id, f"seed_{seed}"), timesteps, profile, config_path,
                     episodes, tuple(scenarios), cpus_per_run, dict(env_overrides or {}), dict(policy_overrides or {}),
                     dict(algorithm_overrides or {})) for seed in seeds for env_id in methods]  # seed-major:
    # runs start in this order, so a grid stopped part-way holds every method at the same seeds
    ray = _start_ray(address, num_cpus)
    task = ray.remote(num_cpus=cpus_per_run, max_retries=0)(run_one)
    pending = {task.remote(spec): spec for spec in specs}
    started, results, failed = time.monotonic(), [], []
    print(f"sweep: {len(specs)} runs ({len(methods)} methods x {len(seeds)} seeds), {cpus_per_run} core(s) each, "
          f"Ray {ray.cluster_resources().get('CPU', 0):.0f} CPU(s)", flush=True)
    try:
        for _ in range(MAX_POLLS):
            if not pending:
                break
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=progress_seconds)
            for reference in ready:
                spec = pending.pop(reference)
                try:
                    results.append(ray.get(reference))
                    print(f"done: {spec.env_id} seed {spec.seed}", flush=True)
                except Exception as error:  # the run's own exception, wrapped by Ray
                    cause = getattr(error, "cause", None) or error
                    failed.append({"env_id": spec.env_id, "seed": spec.seed, "log_dir": spec.log_dir,
                                   "error": f"{type(cause).__name__}: {cause}"})
                    print(f"FAILED: {spec.env_id} seed {spec.seed}: {type(cause).__name__}: {cause}", flush=True)
            if not ready:
                for spec in pending.values():
                    print(_progress(spec, started, timesteps), flush=True)
    except KeyboardInterrupt:
        for reference in pending:
            ray.cancel(reference, force=True)
        print("sweep interrupted: every run resumes from its last checkpoint on the next call", flush=True)
        raise
    summary = _aggregate(results, reps)
    summary["failed"] = failed
    _write(log_dir, summary)
    return summary


def _aggregate(results: list[dict[str, Any]], reps: int) -> dict[str, Any]:
    """Per method and metric: IQM [95 % CI] over runs x families and per family; the first step at
    80 % rolling grasp success (IQM over runs); probabilities of improvement."""
    from sb3_pushgrasp.experiments.stats import interval_estimates, probabilities_of_improvement

    by_method: dict[str, list[dict[str, Any]]] = {}
    for result in results:
        by_method.setdefault(result["env_id"], []).append(result)
    table: dict[str, dict[str, Any]] = {}
    scores: dict[str, dict[str, np.ndarray]] = {metric: {} for metric in METRICS}
    for method, runs in by_method.items():
        families = sorted(runs[0]["evaluations"])
        for metric in METRICS:
            scores[metric][method] = np.array([[run["evaluations"][f][metric] for f in families] for run in runs])
        table[method] = {"seeds": sorted(run["seed"] for run in runs), "families": families,
                         "episodes_per_family": runs[0]["evaluations"][families[0]]["episodes"],
                         "episodes": {f: runs[0]["evaluations"][f]["episodes"] for f in families},
                         "per_family": {family: {} for family in families},
                         "convergence": _convergence(runs, reps)}
    for metric in METRICS:
        if scores[metric]:
            for method, estimate in interval_estimates(scores[metric], reps=reps).items():
                table[method][metric] = estimate
            for method, values in scores[metric].items():
                for column, family in enumerate(table[method]["families"]):
                    estimate = interval_estimates({method: values[:, column:column + 1]}, reps=reps)[method]
                    table[method]["per_family"][family][metric] = estimate
    improvement = probabilities_of_improvement(scores["grasp_success"], reps=reps) if scores["grasp_success"] else {}
    # Grasp success (the paper's metric) counts only the grasps tried: a policy that mostly pushes
    # and grasps rarely can score well on it while clearing nothing, so completion is compared too.
    completion = probabilities_of_improvement(scores["completion"], reps=reps) if scores["completion"] else {}
    return {"runs": results, "table": table, "improvement": improvement, "improvement_completion": completion,
            "improvement_per_family": _improvement_per_family(scores, table, reps)}


def _improvement_per_family(scores: dict[str, dict[str, np.ndarray]], table: dict[str, dict[str, Any]],
                            reps: int) -> dict[str, dict[str, dict[str, tuple[float, float, float]]]]:
    """``{family: {metric: {comparison: (P, low, high)}}}`` on grasp success and completion, over the
    runs of each family that every method was evaluated on (one task: the family)."""
    from sb3_pushgrasp.experiments.stats import probabilities_of_improvement

    shared = set.intersection(*(set(row["families"]) for row in table.values())) if table else set()
    result: dict[str, dict[str, dict[str, tuple[float, float, float]]]] = {}
    for family in sorted(shared):
        result[family] = {}
        for metric in ("grasp_success", "completion"):
            columns = {method: values[:, [table[method]["families"].index(family)]]
                       for method, values in scores[metric].items()}
            result[family][metric] = probabilities_of_improvement(columns, reps=reps)
    return result


def _convergence(runs: list[dict[str, Any]], reps: int) -> dict[str, Any]:
    """First training step at which a full window of 200 grasp attempts reached 80 % (docs/design.md §9),
    per run, and the same at 60 % (``"at_60"``) for methods that do not get to 80 %; a run that never
    did counts as its budget (so the IQM is a lower bound then)."""
    from sb3_pushgrasp.experiments.ablation import THRESHOLD, learning_speed
    from sb3_pushgrasp.experiments.stats import interval_estimates

    at_80 = [learning_speed(run["log_dir"], threshold=THRESHOLD) for run in runs]
    at_60 = [learning_speed(run["log_dir"], threshold=0.6) for run in runs]
    finals = np.array([speed["final_rolling_success"] for speed in at_80])
    result = _steps_to(runs, at_80, reps)
    result.update(at_60=_steps_to(runs, at_60, reps), runs=len(runs),
                  final_rolling_success=interval_estimates({"runs": finals}, reps=reps)["runs"])
    return result


def _steps_to(runs: list[dict[str, Any]], speeds: list[dict[str, Any]], reps: int) -> dict[str, Any]:
    """``steps`` (IQM [95 % CI] over runs of the first step at the threshold of ``speeds``, each run's
    ``learning_speed``; the budget where never) and ``runs_reaching``."""
    from sb3_pushgrasp.experiments.stats import interval_estimates

    crossings = [speed["steps_to_threshold"] for speed in speeds]
    steps = [run_budget(run["log_dir"]) if step is None else step for run, step in zip(runs, crossings, strict=True)]
    return {"steps": interval_estimates({"runs": np.array(steps, dtype=float)}, reps=reps)["runs"],
            "runs_reaching": sum(step is not None for step in crossings)}


def run_budget(log_dir: str) -> int:
    """Actions a run was trained for (its run.json), or the rows of its actions.csv."""
    from sb3_pushgrasp.experiments.plot import read_actions
    from sb3_pushgrasp.experiments.train import read_run_file

    timesteps = (read_run_file(os.path.join(log_dir, "model.zip")) or {}).get("timesteps")
    return int(timesteps) if timesteps else len(read_actions(log_dir))


def _steps(crossing: dict[str, Any]) -> str:
    value, low, high = crossing["steps"]
    return f"{value:.0f} [{low:.0f}, {high:.0f}]"


def format_sweep(summary: dict[str, Any]) -> str:
    """Markdown: a row per method (IQM [95 % CI] over seeds and families), a row per method and
    family, the steps to 80 % rolling success, then the comparisons."""
    from sb3_pushgrasp.experiments.stats import format_interval

    lines = ["| method | seeds | families (episodes each) | grasp success | completion | action efficiency |",
             "| --- | --- | --- | --- | --- | --- |"]
    for method, row in summary["table"].items():
        families = ", ".join(f"{family} ({row['episodes'][family]})" for family in row["families"])
        lines.append(f"| {method} | {len(row['seeds'])} | {families} | "
                     + " | ".join(format_interval(row[m]) for m in METRICS) + " |")
    lines += ["", "| method | family | grasp success | completion | action efficiency |", "| --- | --- | --- | --- | --- |"]
    for method, row in summary["table"].items():
        for family, values in row.get("per_family", {}).items():
            lines.append(f"| {method} | {family} | " + " | ".join(format_interval(values[m]) for m in METRICS) + " |")
    lines += ["", "| method | runs reaching 80 % rolling success | first step at 80 % (IQM; budget where never) "
              "| final rolling success | runs reaching 60 % | first step at 60 % |", "| --- | --- | --- | --- | --- | --- |"]
    for method, row in summary["table"].items():
        if "convergence" in row:
            speed = row["convergence"]
            at_60 = speed.get("at_60")  # absent from sweep.json files written before it was added
            lines.append(f"| {method} | {speed['runs_reaching']} of {speed['runs']} | {_steps(speed)} "
                         f"| {format_interval(speed['final_rolling_success'])} | "
                         + (f"{at_60['runs_reaching']} of {speed['runs']} | {_steps(at_60)} |" if at_60 else "— | — |"))
    if summary["improvement"]:
        completion = summary.get("improvement_completion", {})
        lines += ["", "| comparison | probability of improvement [95 % CI]: grasp success | completion |",
                  "| --- | --- | --- |"]
        lines += [f"| {label} | {_comparison_cells(label, value, completion)} |"
                  for label, value in summary["improvement"].items()]
    lines += _per_family_lines(summary.get("improvement_per_family", {}))
    lines += _pending_lines(summary.get("pending", []))
    for failure in summary.get("failed", []):
        lines.append(f"\nFAILED {failure['env_id']} seed {failure['seed']}: {failure['error']}")
    return "\n".join(lines)


def _comparison_cells(label: str, grasp_success: Any, completion: dict[str, Any]) -> str:
    """``P [low, high] | P [low, high]`` of one comparison on grasp success and completion ('—' where absent)."""
    from sb3_pushgrasp.experiments.stats import format_interval

    other = format_interval(completion[label], percent=False) if label in completion else "—"
    return f"{format_interval(grasp_success, percent=False)} | {other}"


def _per_family_lines(per_family: dict[str, dict[str, dict[str, Any]]]) -> list[str]:
    """Markdown rows: the comparisons family by family (absent from sweep.json files before 2026-12-21)."""
    rows = [f"| {label} | {family} | {_comparison_cells(label, value, metrics['completion'])} |"
            for family, metrics in per_family.items() for label, value in metrics["grasp_success"].items()]
    if not rows:
        return []
    return ["", "| comparison | family | probability of improvement [95 % CI]: grasp success | completion |",
            "| --- | --- | --- | --- |", *rows]


def _pending_lines(pending: list[dict[str, Any]]) -> list[str]:
    """One line per method with its unfinished seeds and the folder that holds their runs."""
    by_method: dict[str, list[dict[str, Any]]] = {}
    for run in pending:
        by_method.setdefault(run["env_id"], []).append(run)
    return [f"\nnot finished: {env_id} seed{'s' if len(runs) > 1 else ''} {', '.join(str(r['seed']) for r in runs)}"
            f" ({os.path.dirname(runs[0]['log_dir'])})" for env_id, runs in by_method.items()]


def report(methods: Sequence[str], seeds: Sequence[int], log_dir: str = os.path.join("runs", "sweep"),
           episodes: int = 50, scenarios: Sequence[str] = ("random",), reps: int = 2000) -> dict[str, Any]:
    """The sweep's tables from the runs already trained and evaluated in ``log_dir``, without Ray
    and without training; the others are listed as ``pending``. Writes what :func:`sweep` writes."""
    results, pending = [], []
    for env_id in methods:
        for seed in seeds:
            run_dir = os.path.join(log_dir, env_id, f"seed_{seed}")
            model_path = os.path.join(run_dir, "model.zip")
            summaries = {}
            for scenario in scenarios:
                found = finished_evaluation(_evaluation_path(run_dir, scenario), model_path, int(seed),
                                            episodes_per_scene(scenario, episodes)) if os.path.isfile(model_path) else None
                if found is not None:
                    summaries[scenario] = _kept(found)
            if len(summaries) == len(scenarios):
                results.append({"env_id": env_id, "seed": int(seed), "log_dir": run_dir, "evaluations": summaries})
            else:
                pending.append({"env_id": env_id, "seed": int(seed), "log_dir": run_dir})
    summary = _aggregate(results, reps)
    summary["failed"], summary["pending"] = [], pending
    _write(log_dir, summary)
    return summary


def _write(log_dir: str, summary: dict[str, Any]) -> None:
    from sb3_pushgrasp.experiments.plot import plot_runs

    os.makedirs(log_dir, exist_ok=True)
    with open(os.path.join(log_dir, "sweep.json"), "w", encoding="utf-8") as handle:
        json.dump(summary, handle, indent=2, default=str)
    with open(os.path.join(log_dir, "sweep.md"), "w", encoding="utf-8") as handle:
        handle.write(format_sweep(summary) + "\n")
    if summary["runs"]:
        plot_runs([r["log_dir"] for r in summary["runs"]], os.path.join(log_dir, "sweep.png"),
                  labels=[r["env_id"] for r in summary["runs"]],
                  title="Grasp success during training: mean over seeds, 95 % bootstrap band")
