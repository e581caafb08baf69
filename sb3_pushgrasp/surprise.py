"""Surprise-prioritised replay, VPG's (Zeng et al. 2018, ``main.py``'s experience replay): after
each action, also learn from a past action of the same primitive with the other outcome, the
more surprising the likelier (docs/design.md §8).

Outcome: rewarded (reward > 0: a grasp that held, a push that paid) or not. Surprise: the
absolute TD error ``|Q(s, a) - target|`` of the slot's last train step, kept by the buffer
(``CompactReplayBuffer.surprise``); a slot never trained counts as the most surprising. Of the n
candidates ranked by surprise (least first), rank ``floor(u n)`` is taken with ``u ~ power(2)``
(density ``2u`` on [0, 1]): rank k with probability ``(2k + 1) / n^2``. VPG takes
``round(u (n - 1))``, which gives the top rank half a bin (with 4 candidates: 0.31 against 0.44
for the next).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from sb3_pushgrasp.actions import ActionCodec

__all__ = ["SurpriseStore", "surprising_slot"]


class SurpriseStore(Protocol):
    """What :func:`surprising_slot` reads of a replay buffer: ``(slots, envs)`` arrays."""

    actions: np.ndarray  # (slots, envs, 1) flat actions
    rewards: np.ndarray  # (slots, envs)
    surprise: np.ndarray  # (slots, envs), NaN where never trained


def surprising_slot(buffer: SurpriseStore, codec: ActionCodec, newest: int, stored: int, env: int = 0) -> int | None:
    """A slot among the first ``stored`` of ``env`` whose action has the primitive of slot ``newest``
    and the other outcome, drawn by rank of surprise (module docstring); None where there is none."""
    actions = buffer.actions[:stored, env].reshape(-1).astype(np.int64)
    primitives = np.asarray(codec.split(actions)[0])
    rewarded = buffer.rewards[:stored, env] > 0
    candidates = np.nonzero((primitives == primitives[newest]) & (rewarded != rewarded[newest]))[0]
    if not len(candidates):
        return None
    surprise = np.nan_to_num(buffer.surprise[candidates, env], nan=np.inf)
    ranked = candidates[np.argsort(surprise, kind="stable")]  # least surprising first
    return int(ranked[min(int(np.random.power(2) * len(ranked)), len(ranked) - 1)])
