"""Play-LMP: a latent plan z encodes how a window of play reaches its goal.

    posterior  q(z | [proprio, objects]_{0:H})        2-layer bidirectional GRU -> MLP -> Gaussian
    prior      p(z | proprio_0, objects_0, goal)      MLP with 3 hidden layers -> Gaussian
    policy     a_t = pi(proprio_t, objects_t, goal, z)   2-layer GRU -> MLP(h -> h -> A)
    loss       E(a_{0:H-1}) + beta * KL(q || p),  z ~ q (reparameterised); at evaluation z = mean of p.
"""

from __future__ import annotations

import abc

import torch
from torch import Tensor, nn
from torch.distributions import Normal

from lerobot_plato.policies.common.config import LatentPlanConfig
from lerobot_plato.policies.common.networks import (
    ProprioSelect,
    RecurrentPolicy,
    SequenceEncoder,
    add_object_noise,
    gaussian,
    kl_divergence,
    masked_action_error,
    mlp,
    weighted_mean,
)
from lerobot_plato.policies.common.policy import PlayPolicy, Trajectory, WindowSample, window_sample_from_batch
from lerobot_plato.policies.play_lmp.configuration_play_lmp import PlayLmpConfig


class LatentPlanModel(nn.Module, abc.ABC):
    """Posterior, prior and latent-conditioned policy; shared by Play-LMP and PLATO (which differ in their inputs)."""

    def __init__(self, config: LatentPlanConfig, prior_in_dim: int):
        super().__init__()
        self.config = config
        p, o, a, z = config.proprio_dim, config.object_dim, config.action_dim, config.latent_dim
        self.posterior = SequenceEncoder(p + o, config.posterior_hidden_size, z, readout=config.posterior_readout)
        self.prior = mlp(prior_in_dim, [config.prior_width] * 3, 2 * z)
        self.policy_proprio = ProprioSelect(config.policy_proprio_indices, p)
        policy_in = len(config.policy_proprio_indices) + 2 * o + z
        self.policy = RecurrentPolicy(policy_in, config.policy_hidden_size, a, head_hidden_layers=1,
                                      memory=config.policy_memory)

    @abc.abstractmethod
    def prior_inputs(self, proprio: Tensor, objects: Tensor, goal: Tensor) -> Tensor:
        """The prior's input. LMP: proprio + objects + goal; PLATO: objects + goal (+ proprio for PLATO-R)."""

    def prior_distribution(self, proprio: Tensor, objects: Tensor, goal: Tensor) -> Normal:
        return gaussian(self.prior(self.prior_inputs(proprio, objects, goal)))

    def plan(self, proprio: Tensor, objects: Tensor, goal: Tensor) -> Tensor:
        """The plan used at evaluation: the prior's mean for the current state and the goal."""
        return self.prior_distribution(proprio, objects, goal).mean

    def act(self, proprio, objects, goal, plan, hidden):
        inputs = torch.cat([self.policy_proprio(proprio), objects, goal, plan], dim=-1)[:, None]
        actions, hidden = self.policy(inputs, hidden)
        return actions[:, 0], hidden

    def noisy_objects(self, objects: Tensor) -> Tensor:
        return add_object_noise(objects, self.config.object_state_noise_std, self.training)

    def encode(self, *windows: Trajectory) -> Normal:
        """Posterior over the concatenation (in time) of `windows`' [proprio, objects]."""
        frames = [torch.cat([w.state, self.noisy_objects(w.environment_state)], dim=-1) for w in windows]
        return self.posterior(torch.cat(frames, dim=1))

    def decode(self, windows: list[Trajectory], goals: list[Tensor], z: Tensor) -> list[Tensor]:
        """Per-sample action error (B,) of the policy on the first H-1 frames of each window, given its goal and z.

        All windows go through the policy GRU as one batch (PLATO decodes tau(i) and tau(-) with the same z).
        """
        steps = windows[0].action.shape[1] - 1
        inputs = torch.cat(
            [
                torch.cat(
                    [
                        self.policy_proprio(w.state[:, :steps]),
                        self.noisy_objects(w.environment_state[:, :steps]),
                        g[:, None].expand(-1, steps, -1),
                        z[:, None].expand(-1, steps, -1),
                    ],
                    dim=-1,
                )
                for w, g in zip(windows, goals, strict=True)
            ]
        )
        predicted, _ = self.policy(inputs)
        targets = torch.cat([w.action[:, :steps] for w in windows])
        valid = torch.cat([w.valid[:, :steps] for w in windows])
        error = masked_action_error(predicted, targets, valid, squared=self.config.squared_action_error)
        return list(error.split(z.shape[0]))


class PlayLmpModel(LatentPlanModel):
    def __init__(self, config: PlayLmpConfig):
        super().__init__(config, prior_in_dim=config.proprio_dim + 2 * config.object_dim)

    def prior_inputs(self, proprio, objects, goal):
        return torch.cat([proprio, objects, goal], dim=-1)

    def loss(self, sample: WindowSample) -> tuple[Tensor, dict]:
        w = sample.window
        posterior = self.encode(w)
        prior = self.prior_distribution(w.state[:, 0], self.noisy_objects(w.environment_state[:, 0]), sample.goal)
        z = posterior.rsample()
        (action_error,) = self.decode([w], [sample.goal], z)
        kl = kl_divergence(posterior, prior)
        loss = weighted_mean(action_error + self.config.beta * kl, sample.weight)
        return loss, {
            "action_loss": weighted_mean(action_error, sample.weight).item(),
            "kl": weighted_mean(kl, sample.weight).item(),
            **sample.diagnostics,
        }


class PlayLmpPolicy(PlayPolicy):
    config_class = PlayLmpConfig
    name = "play_lmp"

    def build_model(self, config: PlayLmpConfig) -> PlayLmpModel:
        return PlayLmpModel(config)

    def sample_from_batch(self, batch: dict[str, Tensor]) -> WindowSample:
        return window_sample_from_batch(batch)
