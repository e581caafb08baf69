"""PushGraspPolicy: an SB3 DQNPolicy whose Q networks are PushGraspQNetworks."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.dqn.policies import DQNPolicy

from sb3_pushgrasp.policies.q_network import PushGraspQNetwork, check_spaces, precision_choice

__all__ = ["PAPER_OPTIMIZER_KWARGS", "Q_NET_ARGUMENTS", "PushGraspPolicy", "add_sb3_dqn_alias"]

# The paper's optimiser: SGD, momentum 0.9, weight decay 2e-5 (lr 1e-4 comes from the algorithm).
PAPER_OPTIMIZER_KWARGS = {"momentum": 0.9, "weight_decay": 2e-5}
# What passes through to PushGraspQNetwork, with its defaults (the paper's network).
Q_NET_ARGUMENTS: dict[str, Any] = {
    name: parameter.default for name, parameter in inspect.signature(PushGraspQNetwork.__init__).parameters.items()
    if name not in ("self", "observation_space", "action_space", "normalize_images")
}


class PushGraspPolicy(DQNPolicy):
    """DQN policy over flat push/grasp x rotation x pixel actions (docs/design.md §7).

    Keyword arguments of :class:`~sb3_pushgrasp.policies.q_network.PushGraspQNetwork` (``num_rotations``,
    ``backbone``, ``pretrained``, ``input_zoom``, ``rotation_chunk``, ``precision``, ``channels_last``:
    :data:`Q_NET_ARGUMENTS`, with the network's defaults) pass through; the optimiser defaults to
    the paper's SGD.
    """

    q_net: PushGraspQNetwork
    q_net_target: PushGraspQNetwork

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Discrete,
        lr_schedule: Callable[[float], float],
        optimizer_class: type[torch.optim.Optimizer] = torch.optim.SGD,
        optimizer_kwargs: dict[str, Any] | None = None,
        **q_net_kwargs: Any,
    ) -> None:
        unknown = sorted(set(q_net_kwargs) - set(Q_NET_ARGUMENTS))
        if unknown:
            hint = ("; PushGraspPolicy has no MLP head for net_arch to shape (RL-Zoo's dqn sampler sets it): search "
                    "with 'sb3-pushgrasp zoo --algo dqn|pushgrasp_dqn ... -optimize', whose sampler keeps the "
                    "configured network") if "net_arch" in unknown else ""
            raise ValueError(f"unknown PushGraspPolicy arguments {unknown}; allowed: {', '.join(Q_NET_ARGUMENTS)}, "
                             f"optimizer_class, optimizer_kwargs{hint}")
        kwargs = {**Q_NET_ARGUMENTS, **q_net_kwargs}  # the Q-network's own defaults
        check_spaces(observation_space, action_space, kwargs["num_rotations"])
        # Saved resolved: a loaded model runs in the precision it was built with.
        kwargs["precision"], self.precision_reason = precision_choice(kwargs["precision"])
        self.q_net_kwargs = kwargs
        if optimizer_kwargs is None and optimizer_class is torch.optim.SGD:
            optimizer_kwargs = dict(PAPER_OPTIMIZER_KWARGS)
        super().__init__(observation_space, action_space, lr_schedule, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs, normalize_images=False)
        # Evaluation mode from the start, as after SB3's predict: a freshly built or loaded policy
        # gives the same Q values however it is first called. Training switches to train mode itself.
        self.set_training_mode(False)

    def q_maps(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """Every Q value of one observation or a batch, in evaluation mode, without gradients.

        :param observation: ``{"color": (3, S, S) uint8, "height": (1, S, S)}``, or with a leading batch axis.
        :return: float32 ``(P, R, S, S)`` for one observation, ``(B, P, R, S, S)`` for a batch, in
            :class:`~sb3_pushgrasp.actions.ActionCodec` order.
        """
        self.set_training_mode(False)
        tensors, vectorized = self.obs_to_tensor(observation)
        with torch.no_grad():
            maps = self.q_net.q_maps(tensors).float().cpu().numpy()  # type: ignore[arg-type]
        return maps if vectorized else maps[0]

    def make_q_net(self) -> PushGraspQNetwork:  # type: ignore[override]
        return PushGraspQNetwork(self.observation_space, self.action_space, **self.q_net_kwargs).to(self.device)  # type: ignore[arg-type]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        for key in ("net_arch", "activation_fn", "features_extractor_class", "features_extractor_kwargs",
                    "normalize_images"):
            data.pop(key, None)
        data.update(self.q_net_kwargs)
        return data



def add_sb3_dqn_alias() -> None:
    """Let SB3's own ``DQN("PushGraspPolicy", env)`` find this policy (``PushGraspDQN`` declares the
    alias on its class and needs nothing). The one place that touches SB3's global table
    (docs/design.md §7): RL-Zoo's ``--algo dqn --gym-packages sb3_pushgrasp`` builds
    ``DQN("PushGraspPolicy", ...)`` from a config after importing SB3 and then our package."""
    DQN.policy_aliases["PushGraspPolicy"] = PushGraspPolicy
