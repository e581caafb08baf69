"""Issue 29's Table I from the ``table_I*.json`` files next to this script, as ``sb3-pushgrasp
generalization --output`` writes them: one row per model, arrangement and test group, each novel
shape as ``grasped / appearances`` (the paper's count: the shape was held at some point of its
scene) and, after the slash, held at the first grasp aimed at it (the strict count). From the
repository root: ``.venv/bin/python docs/results/blend/table_one.py`` writes ``table_I.md`` here.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from sb3_pushgrasp.experiments.generalization import NOVEL, PAPER_TABLE

HERE = Path(__file__).resolve().parent


def model_name(path: Path) -> str:
    """``table_I[_packed]_<model>.json`` -> ``<model>``."""
    stem = path.stem.removeprefix("table_I_").removeprefix("packed_")
    return "shipped model" if stem == "shipped" else stem.replace("_seed_", " seed ")


def order(path: Path) -> tuple[bool, int, str]:
    """Scattered first; within an arrangement the shipped model, then PushGrasp-v0, then the others."""
    name = model_name(path)
    rank = 0 if name == "shipped model" else 1 if name.startswith("PushGrasp-v0") else 2
    return "packed" in path.stem, rank, name


def cell(counts: list[int], aims: dict[str, int]) -> str:
    """``grasped/appearances (first aimed grasp held)``."""
    grasped, appearances = counts
    return f"{grasped}/{appearances} ({aims['first_held']})"


def rows(path: Path) -> list[str]:
    """The table's rows for one ``generalization --output`` file."""
    table = json.loads(path.read_text(encoding="utf-8"))
    name, arrangement = model_name(path), table.get("arrangement", "scattered")
    return [f"| {name} | {arrangement} | {group} | "
            + " | ".join(cell(table[group][shape], table["aims"][group][shape]) for shape in NOVEL) + " |"
            for group in PAPER_TABLE]


def main(root: Path) -> str:
    files = sorted(root.glob("table_I*.json"), key=order)
    if not files:
        raise SystemExit(f"no table_I*.json under {root} (sb3-pushgrasp generalization --output writes them)")
    lines = ["# Table I on the Franka Hand (issue 29)", "",
             "Each novel shape appears 30 times per test group (the paper's protocol, `sb3-pushgrasp "
             "generalization`); a cell is the paper's count, the shape grasped at some point of its scene, "
             "and in brackets the strict count, held at the first grasp aimed at it. Scattered: the six "
             "objects apart (the paper's scenes); packed: in groups 0.5 mm apart (`--arrangement packed`).", "",
             "| model | arrangement | test group | triangle | semicircle | cylinder |",
             "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| the paper's method (its Table I) | scattered | {group} | " + " | ".join(f"{n}/30" for n in counts) + " |"
              for group, counts in PAPER_TABLE.items()]
    for path in files:
        lines += rows(path)
    text = "\n".join(lines) + "\n"
    (root / "table_I.md").write_text(text, encoding="utf-8")
    return text


if __name__ == "__main__":
    print(main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE), end="")
