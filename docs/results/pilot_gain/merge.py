"""One validation file from two evaluations of the same model on consecutive seeds (issue 28's aids):
``.venv/bin/python docs/results/pilot_gain/merge.py FIRST.json MORE.json OUT.json [NOTE]``. The
episodes are concatenated and the summary recomputed from them (``experiments.evaluate.summarize``);
NOTE (for example the machine) is kept in the file."""

from __future__ import annotations

import json
import sys

from sb3_pushgrasp.experiments.evaluate import EpisodeStats, summarize


def merge(first: str, more: str, output: str, note: str = "") -> dict:
    parts = []
    for path in (first, more):
        with open(path, encoding="utf-8") as handle:
            parts.append(json.load(handle))
    if parts[0]["env_id"] != parts[1]["env_id"] or parts[0]["scenario"] != parts[1]["scenario"]:
        raise ValueError(f"{first} and {more} are not evaluations of one env id on one scenario")
    episodes = parts[0]["per_episode"] + parts[1]["per_episode"]
    seeds = [episode["seed"] for episode in episodes]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"{first} and {more} share episode seeds")
    merged = {key: parts[0][key] for key in ("model", "env_id", "env_kwargs", "scenario", "failure_memory")}
    merged.update(seed=parts[0]["seed"], note=note, merged_from=[first, more],
                  **summarize([EpisodeStats(**episode) for episode in episodes]), per_episode=episodes)
    with open(output, "w", encoding="utf-8") as handle:
        json.dump(merged, handle, indent=2)
    return merged


if __name__ == "__main__":
    summary = merge(*sys.argv[1:4], *(sys.argv[4:5]))
    print(f"{sys.argv[3]}: {summary['episodes']} episodes, grasp success {summary['grasp_success']:.1%}, "
          f"completion {summary['completion']:.1%}, action efficiency {summary['action_efficiency']:.1%}")
