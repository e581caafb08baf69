"""``sb3-pushgrasp zoo ...``: RL-Zoo's train with PushGraspDQN registered as algo ``pushgrasp_dqn``."""

from __future__ import annotations

import sys
from collections.abc import Sequence

__all__ = ["ALGO_NAME", "register_with_zoo", "run_zoo"]

ALGO_NAME = "pushgrasp_dqn"


def register_with_zoo() -> None:
    """Add PushGraspDQN to RL-Zoo's algorithms (``rl_zoo3.utils.ALGOS``)."""
    try:
        from rl_zoo3 import utils
    except ImportError:
        raise ValueError("zoo needs RL-Zoo: pip install 'sb3-pushgrasp[zoo]'") from None
    import sb3_pushgrasp  # noqa: F401  (env ids and the policy alias)
    from sb3_pushgrasp.dqn import PushGraspDQN

    utils.ALGOS[ALGO_NAME] = PushGraspDQN


def run_zoo(arguments: Sequence[str]) -> int:
    """Run ``rl_zoo3.train`` with ``arguments``, PushGraspDQN added before it parses them."""
    register_with_zoo()
    from rl_zoo3.train import train

    saved = sys.argv
    sys.argv = ["rl_zoo3.train", *arguments]
    try:
        train()
    finally:
        sys.argv = saved
    return 0
