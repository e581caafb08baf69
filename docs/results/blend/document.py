"""Refresh the generated tables of ``docs/paper_claims.md`` (issue 29's results document) from the
files of this folder: each block between ``<!-- begin NAME -->`` and ``<!-- end NAME -->`` is
replaced, the prose around the blocks is left as written. From the repository root:
``.venv/bin/python docs/results/blend/document.py`` (every stage of ``grid.sh`` runs it last).

Blocks: ``grid`` (per method, the seeds trained and evaluated, and the commits that trained them),
``runs`` (a row per evaluated run),
``sweep`` (``sweep.md`` without its list of unfinished runs), ``claims`` (``claims.md``'s tables),
``training`` (``training.md``) and ``table_one`` (``table_I.md``'s table).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from sb3_pushgrasp.experiments.collected import evaluated_runs, run_seed

from claims import FAMILIES  # the scripts beside this one: the same families and methods
from figures import METHODS, run_folders

HERE = Path(__file__).resolve().parent
DOCUMENT = HERE.parents[1] / "paper_claims.md"
PLANNED = {"PushGraspGain-v0": 5, "PushGrasp-v0": 5, "GraspOnly-v0": 5}  # the others: 3


def _seed_list(runs: list[Path]) -> str:
    return ", ".join(run.name.removeprefix("seed_") for run in runs) or "none"


def grid_table(root: Path) -> str:
    """Markdown: a row per method with the seeds trained, those evaluated on every family and the
    lone cube, the seeds planned, and the commits whose code trained them."""
    lines = ["| method | seeds trained | evaluated on every family | seeds planned | trained by commit |",
             "| --- | --- | --- | --- | --- |"]
    runs = run_folders(root)  # the trained ones: with their actions.csv
    for env_id in METHODS:
        trained = [run for method, run in runs if method == env_id]
        complete = evaluated_runs(root, env_id, (*FAMILIES, "lone_cube"))
        evaluated = [run for run in trained if run_seed(run) in complete]
        commits = sorted({json.loads((run / "run.json").read_text())["code"]["commit"][:7]
                          for run in trained if (run / "run.json").is_file()})
        lines.append(f"| {env_id} | {_seed_list(trained)} | {_seed_list(evaluated)} | "
                     f"{PLANNED.get(env_id, 3)} | {', '.join(commits) or '—'} |")
    return "\n".join(lines)


def _percent(value: float) -> str:
    return f"{100 * value:.1f} %"


def runs_table(root: Path) -> str:
    """Markdown: a row per run evaluated on every family and the lone cube: grasp success and
    completion as the mean of the four families, the challenging suite's own, greedy pushes per
    episode (mean of the families) and the lone cube's actions for its cubes."""
    lines = ["| method | seed | grasp success (mean of 4 families) | completion (mean of 4) | challenging: grasp "
             "success | challenging: completion | pushes per episode | lone cube: cubes held / actions |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for env_id in METHODS:
        for seed, run in evaluated_runs(root, env_id, (*FAMILIES, "lone_cube")).items():
            mean = {key: sum(run[family][key] for family in FAMILIES) / len(FAMILIES)
                    for key in ("grasp_success", "completion", "pushes_per_episode")}
            cube = run["lone_cube"]["per_episode"]
            held, actions = sum(e["objects_grasped"] for e in cube), sum(e["actions"] for e in cube)
            lines.append(f"| {env_id} | {seed} | {_percent(mean['grasp_success'])} | {_percent(mean['completion'])} | "
                         f"{_percent(run['challenging']['grasp_success'])} | {_percent(run['challenging']['completion'])}"
                         f" | {mean['pushes_per_episode']:.2f} | {held} / {actions} |")
    return "\n".join(lines)


def tables_of(path: Path) -> str:
    """The markdown tables of ``path`` (its table lines and the blank lines between them), without
    headings, prose or the sweep's 'not finished' lines."""
    kept = [line for line in path.read_text(encoding="utf-8").splitlines() if line.startswith("|") or not line.strip()]
    return re.sub(r"\n{3,}", "\n\n", "\n".join(kept)).strip()


def blocks(root: Path) -> dict[str, str]:
    return {"grid": grid_table(root), "runs": runs_table(root), "sweep": tables_of(root / "sweep.md"),
            "claims": tables_of(root / "claims.md"), "training": tables_of(root / "training.md"),
            "table_one": tables_of(root / "table_I.md")}


def refresh(text: str, contents: dict[str, str]) -> str:
    """``text`` with each ``<!-- begin NAME -->`` ... ``<!-- end NAME -->`` block holding ``contents[NAME]``."""
    for name, body in contents.items():
        pattern = re.compile(rf"(<!-- begin {name} -->\n)(?:.*?\n)?(<!-- end {name} -->)", re.DOTALL)
        if not pattern.search(text):
            raise SystemExit(f"{DOCUMENT} has no block '{name}' (<!-- begin {name} --> ... <!-- end {name} -->)")
        text = pattern.sub(lambda match, body=body: match.group(1) + body + "\n" + match.group(2), text)
    return text


def main(root: Path) -> None:
    DOCUMENT.write_text(refresh(DOCUMENT.read_text(encoding="utf-8"), blocks(root)), encoding="utf-8")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
