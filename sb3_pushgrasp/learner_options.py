"""PushGraspDQN's own keyword arguments, checked before anything is built: a ``ValueError`` names
each bad value and what is allowed (docs/design.md §8)."""

from __future__ import annotations

__all__ = ["EXPLORATIONS", "LOSSES", "MEMORY_GRASPS", "MEMORY_PUSHES", "check_learner_options", "check_memory_pushes"]

EXPLORATIONS = ("primitive", "uniform", "object", "beside", "shear", "access")
LOSSES = ("huber", "mse")
MEMORY_PUSHES = ("best", "shear")
MEMORY_GRASPS = ("any", "pads")


def _is_count(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int) and value >= 0


def check_learner_options(exploration: str, loss: str, grasp_first: int, surprise_replay: bool, train_on_newest: bool,
                          overlap_env_step: bool | str, training_memory: int | None, memory_pushes: str = "best",
                          memory_grasps: str = "any") -> None:
    """Raise for a value PushGraspDQN does not take (its docstring says what each means)."""
    if exploration not in EXPLORATIONS:
        raise ValueError(f"unknown exploration {exploration!r}; allowed: {', '.join(EXPLORATIONS)}")
    if loss not in LOSSES:
        raise ValueError(f"unknown loss {loss!r}; allowed: {', '.join(LOSSES)}")
    if not _is_count(grasp_first):
        raise ValueError(f"grasp_first must be a number of steps >= 0, got {grasp_first!r}")
    if grasp_first and exploration == "uniform":
        raise ValueError("grasp_first needs exploration 'object' or 'primitive' (a uniform draw ignores primitives)")
    if surprise_replay and not train_on_newest:
        raise ValueError("surprise_replay replays against the newest transition: it needs train_on_newest=True")
    if not isinstance(overlap_env_step, bool) and overlap_env_step != "auto":
        raise ValueError(f"overlap_env_step must be 'auto', True or False, got {overlap_env_step!r}")
    if training_memory is not None and not _is_count(training_memory):
        raise ValueError(f"training_memory must be None or a number of refused grasps >= 0, got {training_memory!r}")
    if training_memory is not None and exploration == "uniform":
        raise ValueError("training_memory needs exploration 'object', 'beside', 'shear', 'access' or 'primitive' "
                         "(SB3's uniform draw acts without it)")
    check_memory_pushes(memory_pushes, memory_grasps)


def check_memory_pushes(memory_pushes: str, memory_grasps: str = "any") -> None:
    """Raise for a ``memory_pushes`` or ``memory_grasps`` (PushGraspDQN's, GreedyActor's ``pushes``
    and ``grasps``) that is not one of :data:`MEMORY_PUSHES` or :data:`MEMORY_GRASPS`."""
    if memory_pushes not in MEMORY_PUSHES:
        raise ValueError(f"unknown memory_pushes {memory_pushes!r}; allowed: {', '.join(MEMORY_PUSHES)}")
    if memory_grasps not in MEMORY_GRASPS:
        raise ValueError(f"unknown memory_grasps {memory_grasps!r}; allowed: {', '.join(MEMORY_GRASPS)}")
