"""The house rules of docs/design.md §2, checked on the source: layers import downwards only, no
import cycle, no file over 400 lines, and the path from ``env.step`` to the physics never climbs."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "sb3_pushgrasp"
MAX_LINES = 400

# Units of the package, lowest first: a module may import its own unit's modules (acyclically) and
# those of lower layers only. docs/design.md §2 draws the same picture.
LAYERS: dict[str, int] = {
    "_lazy": 0, "actions": 0, "allocator": 0, "files": 0, "info": 0, "learner_options": 0, "profiles": 0, "vision": 0,
    "vec_env": 1,
    "sim": 1, "buffers": 1, "callbacks": 1, "policies": 1, "exploration": 1, "failure_memory": 1, "surprise": 1,
    "target_values": 1,
    "envs": 2, "dqn": 2,
    "": 3,  # the package's __init__: public names, env registration
    "experiments": 4,
    "cli": 5, "__main__": 6,
}
FORBIDDEN = {"policies": {"sim", "envs"}, "envs": {"policies", "dqn", "buffers"}, "sim": {"envs"}}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def imports_of(module: str) -> set[str]:
    """Every sb3_pushgrasp module ``module`` imports, at the top or inside functions."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            submodules = {f"{base}.{alias.name}" for alias in node.names if f"{base}.{alias.name}" in MODULES}
            found |= submodules or {base}
    return {name for name in found if name in MODULES and name != module}


GRAPH = {module: imports_of(module) for module in MODULES}


def test_layers_import_downwards_only():
    climbing = [f"{module} -> {target}" for module, targets in GRAPH.items() for target in targets
                if LAYERS[unit(target)] > LAYERS[unit(module)]
                or (LAYERS[unit(target)] == LAYERS[unit(module)] and unit(target) != unit(module))
                or unit(target) in FORBIDDEN.get(unit(module), set())]
    assert not climbing, "imports that climb or cross a layer:\n" + "\n".join(climbing)


def test_no_import_cycle():
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module] = 1
        stack.append(module)
        for target in sorted(GRAPH[module]):
            if state.get(target) == 1:
                return [*stack[stack.index(target):], target]
            if target not in state and (cycle := visit(target)):
                return cycle
        stack.pop()
        state[module] = 2
        return None

    for module in MODULES:
        if module not in state:
            cycle = visit(module)
            assert cycle is None, " -> ".join(cycle)


@pytest.mark.parametrize("folder", ["sb3_pushgrasp", "tests", "benchmarks"])
def test_no_file_over_400_lines(folder):
    long = {str(path.relative_to(ROOT)): n for path in sorted((ROOT / folder).rglob("*.py"))
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, long


def test_env_step_reaches_the_physics_through_the_tabletop_only():
    """The env talks to its world through Tabletop's methods, never to the simulator or the robot."""
    source = MODULES["sb3_pushgrasp.envs.push_grasp_env"].read_text(encoding="utf-8")
    for reach in ("world.sim", "world.robot", ".client", "sim.primitives import grasp", "remove_objects_outside"):
        assert reach not in source, reach
    below = {target for target in GRAPH["sb3_pushgrasp.envs.push_grasp_env"] if unit(target) == "sim"}
    assert "sb3_pushgrasp.sim.tabletop" in below
    assert not below & {"sb3_pushgrasp.sim.panda", "sb3_pushgrasp.sim.placement", "sb3_pushgrasp.sim.objects"}, below


def test_the_raw_pybullet_client_is_called_in_five_files():
    """Simulator (the client's owner), Panda and its finger drive, object building and cameras; nowhere else."""
    allowed = {"simulator.py", "panda.py", "fingers.py", "objects.py", "cameras.py"}
    calling = {path.name for path in PACKAGE.rglob("*.py") if ".client." in path.read_text(encoding="utf-8")
               or "client.get" in path.read_text(encoding="utf-8")}
    assert calling <= allowed, calling - allowed


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.lstrip("#").strip().lower())
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    found, in_code = set(), False
    for line in path.read_text(encoding="utf-8").splitlines():
        in_code ^= line.startswith("```")
        if not in_code and line.startswith("#"):
            found.add(_slug(line))
    return found


def test_the_readme_is_short_and_every_documentation_link_resolves():
    """A newcomer's README (at most 250 lines); every relative link of it and of docs/ names a file
    that exists and, for Markdown, a heading that exists."""
    assert len((ROOT / "README.md").read_text(encoding="utf-8").splitlines()) <= 250
    broken = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text(encoding="utf-8")):
            if re.match(r"^[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            resolved = (page.parent / path).resolve() if path else page
            if not resolved.exists() or (anchor and resolved.suffix == ".md" and anchor not in _anchors(resolved)):
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert not broken, broken
