"""Play-GCBC: goal-conditioned behaviour cloning on windows of play.

    a_t = pi(proprio_t, objects_t, goal)            2-layer GRU + MLP(h -> h -> h -> A)
    loss = E(a_{0:H-1}, normalised action targets), E = `action_loss` (MSE by default, MAE in the paper)
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from lerobot_plato.policies.common.networks import (
    ProprioSelect,
    RecurrentPolicy,
    add_object_noise,
    masked_action_error,
    weighted_mean,
)
from lerobot_plato.policies.common.policy import PlayPolicy, WindowSample, window_sample_from_batch
from lerobot_plato.policies.play_gcbc.configuration_play_gcbc import PlayGcbcConfig


class PlayGcbcModel(nn.Module):
    def __init__(self, config: PlayGcbcConfig):
        super().__init__()
        self.config = config
        self.policy_proprio = ProprioSelect(config.policy_proprio_indices, config.proprio_dim)
        in_dim = len(config.policy_proprio_indices) + 2 * config.object_dim
        self.policy = RecurrentPolicy(in_dim, config.policy_hidden_size, config.action_dim, head_hidden_layers=2,
                                      memory=config.policy_memory)

    def plan(self, proprio: Tensor, objects: Tensor, goal: Tensor) -> None:
        return None

    def act(self, proprio, objects, goal, plan, hidden):
        actions, hidden = self.policy(torch.cat([self.policy_proprio(proprio), objects, goal], dim=-1)[:, None], hidden)
        return actions[:, 0], hidden

    def loss(self, sample: WindowSample) -> tuple[Tensor, dict]:
        w = sample.window
        steps = w.action.shape[1] - 1  # the last frame is the goal
        objects = add_object_noise(w.environment_state[:, :steps], self.config.object_state_noise_std, self.training)
        goal = sample.goal[:, None].expand(-1, steps, -1)
        predicted, _ = self.policy(torch.cat([self.policy_proprio(w.state[:, :steps]), objects, goal], dim=-1))
        error = masked_action_error(predicted, w.action[:, :steps], w.valid[:, :steps],
                                    squared=self.config.squared_action_error)
        loss = weighted_mean(error, sample.weight)
        return loss, {"action_loss": loss.item(), **sample.diagnostics}


class PlayGcbcPolicy(PlayPolicy):
    config_class = PlayGcbcConfig
    name = "play_gcbc"

    def build_model(self, config: PlayGcbcConfig) -> PlayGcbcModel:
        return PlayGcbcModel(config)

    def sample_from_batch(self, batch: dict[str, Tensor]) -> WindowSample:
        return window_sample_from_batch(batch)

