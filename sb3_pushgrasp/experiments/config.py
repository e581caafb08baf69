"""RL-Zoo style configs: top-level env ids, each with n_timesteps, policy, env_kwargs, policy_kwargs,
callback and the algorithm's keyword arguments."""

from __future__ import annotations

import ast
import importlib
import inspect
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["CONFIG_DIR", "TrainConfig", "default_config_path", "load_config", "parse_kwargs"]

CONFIG_DIR = Path(__file__).resolve().parents[2] / "zoo_configs"
RESERVED = ("n_timesteps", "policy", "env_kwargs", "policy_kwargs", "callback", "env_wrapper", "n_envs")


@dataclass
class TrainConfig:
    """One config entry, parsed."""

    env_id: str
    n_timesteps: int
    policy: str = "PushGraspPolicy"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    callbacks: list[str] = field(default_factory=list)
    algorithm_kwargs: dict[str, Any] = field(default_factory=dict)


def default_config_path(profile: str) -> Path:
    """``zoo_configs/pushgrasp_dqn_<profile>.yml`` of the source tree."""
    return CONFIG_DIR / f"pushgrasp_dqn_{profile}.yml"


def _literal(node: ast.AST) -> Any:
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
        return {kw.arg: _literal(kw.value) for kw in node.keywords}
    if isinstance(node, ast.Dict):
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values, strict=True)}  # type: ignore[arg-type]
    if isinstance(node, (ast.List, ast.Tuple)):
        values = [_literal(v) for v in node.elts]
        return values if isinstance(node, ast.List) else tuple(values)
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in ("th", "torch", "nn"):
        import torch

        module = torch if node.value.id in ("th", "torch") else torch.nn
        return getattr(module, node.attr)
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute):  # th.optim.Adam, torch.nn.ReLU
        parent = _literal(node.value)
        return getattr(parent, node.attr)
    return ast.literal_eval(node)


def parse_kwargs(value: Any, name: str) -> dict[str, Any]:
    """A mapping, or RL-Zoo's string form (``"dict(a=1, b='x')"``), parsed without ``eval``."""
    if value is None:
        return {}
    if isinstance(value, dict):
        return dict(value)
    if isinstance(value, str):
        try:
            parsed = _literal(ast.parse(value, mode="eval").body)
        except (ValueError, SyntaxError, AttributeError) as error:
            raise ValueError(f"{name} {value!r} is not a mapping or a dict(...) of literals: {error}") from None
        if isinstance(parsed, dict):
            return parsed
    raise ValueError(f"{name} must be a mapping or a string like \"dict(key=value)\", got {value!r}")


def _algorithm_parameters() -> set[str]:
    from sb3_pushgrasp.dqn import PushGraspDQN
    from stable_baselines3 import DQN

    names: set[str] = set()
    for cls in (PushGraspDQN, DQN):
        names |= set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env", "kwargs"}
    return names


def load_config(path: str | os.PathLike, env_id: str) -> TrainConfig:
    """The entry for ``env_id`` in an RL-Zoo style YAML file; ``ValueError`` on anything amiss."""
    import yaml

    try:
        with open(path, encoding="utf-8") as handle:
            data = yaml.safe_load(handle)
    except OSError as error:
        raise ValueError(f"config file {os.fspath(path)!r} could not be read: {error}") from None
    except yaml.YAMLError as error:
        raise ValueError(f"config file {os.fspath(path)!r} is not valid YAML: {error}") from None
    if not isinstance(data, dict) or env_id not in data:
        known = ", ".join(data) if isinstance(data, dict) else "none"
        raise ValueError(f"config file {os.fspath(path)!r} has no entry for {env_id!r}; entries: {known}")
    entry = dict(data[env_id])
    if "n_timesteps" not in entry:
        raise ValueError(f"config entry {env_id!r} in {os.fspath(path)!r} needs n_timesteps")
    callbacks = entry.get("callback") or []
    callbacks = [callbacks] if isinstance(callbacks, str) else list(callbacks)
    algorithm_kwargs = {k: v for k, v in entry.items() if k not in RESERVED}
    unknown = sorted(set(algorithm_kwargs) - _algorithm_parameters())
    if unknown:
        raise ValueError(f"config entry {env_id!r}: unknown PushGraspDQN arguments {unknown}")
    return TrainConfig(
        env_id=env_id,
        n_timesteps=int(float(entry["n_timesteps"])),
        policy=str(entry.get("policy", "PushGraspPolicy")),
        env_kwargs=parse_kwargs(entry.get("env_kwargs"), "env_kwargs"),
        policy_kwargs=parse_kwargs(entry.get("policy_kwargs"), "policy_kwargs"),
        callbacks=[str(c) for c in callbacks],
        algorithm_kwargs=algorithm_kwargs,
    )


def import_callback(path: str) -> Any:
    """``"package.module.ClassName"`` -> an instance (no arguments)."""
    module_name, _, class_name = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module_name), class_name)()
    except (ImportError, AttributeError, ValueError) as error:
        raise ValueError(f"callback {path!r} could not be imported: {error}") from None
