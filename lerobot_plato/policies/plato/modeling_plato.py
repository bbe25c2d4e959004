"""PLATO: latent affordances learned from interactions segmented out of play.

    posterior  q(z | [proprio, objects] over tau(i))            (PLATO-PRE: over tau(-) then tau(i))
    prior      p(z | objects at the start of tau(i), goal)      (PLATO-R: + proprio)
    policy     one network, run on tau(i) and on tau(-), both with z ~ q and the goal of tau(i)
    loss       E(tau(i)) + beta * KL(q || p) + alpha * E(tau(-)), E = `action_loss` (MSE by default, MAE in the paper)

The networks are Play-LMP's (`LatentPlanModel`); only their inputs and the training windows differ. Windows come
from `lerobot_plato.sampling`: uniformly over interactions in the fast trainer, and, under stock `lerobot-train`,
from a long window around each sampled frame, segmented in `sample_from_batch` with the same code.
"""

from __future__ import annotations

import torch
from torch import Tensor

from lerobot_plato.policies.common.config import ACTION, CONTACT, ENV_STATE, STATE
from lerobot_plato.policies.common.networks import kl_divergence, weighted_mean
from lerobot_plato.policies.common.policy import InteractionSample, PlayPolicy, take, trajectory
from lerobot_plato.policies.play_lmp.modeling_play_lmp import LatentPlanModel
from lerobot_plato.policies.plato.configuration_plato import PlatoConfig
from lerobot_plato.sampling import interactions_from_windows, sample_interaction_windows


class PlatoModel(LatentPlanModel):
    config: PlatoConfig

    def __init__(self, config: PlatoConfig):
        prior_in = 2 * config.object_dim + (config.proprio_dim if config.prior_includes_proprio else 0)
        super().__init__(config, prior_in_dim=prior_in)

    def prior_inputs(self, proprio, objects, goal):
        if self.config.prior_includes_proprio:
            return torch.cat([proprio, objects, goal], dim=-1)
        return torch.cat([objects, goal], dim=-1)

    def loss(self, sample: InteractionSample) -> tuple[Tensor, dict]:
        interaction, pre = sample.interaction, sample.pre_interaction
        if self.config.posterior_includes_pre_interaction:
            posterior = self.encode(pre, interaction)
        else:
            posterior = self.encode(interaction)
        prior = self.prior_distribution(
            interaction.state[:, 0], self.noisy_objects(interaction.environment_state[:, 0]), sample.goal
        )
        z = posterior.rsample()
        error_interaction, error_pre = self.decode(
            [interaction, pre], [sample.goal, sample.pre_interaction_goal], z
        )
        kl = kl_divergence(posterior, prior)
        per_sample = error_interaction + self.config.beta * kl + self.config.pre_interaction_weight * error_pre
        loss = weighted_mean(per_sample, sample.weight)
        return loss, {
            "action_loss": weighted_mean(error_interaction, sample.weight).item(),
            "pre_interaction_loss": weighted_mean(error_pre, sample.weight).item(),
            "kl": weighted_mean(kl, sample.weight).item(),
            **sample.diagnostics,
        }


class PlatoPolicy(PlayPolicy):
    config_class = PlatoConfig
    name = "plato"

    def build_model(self, config: PlatoConfig) -> PlatoModel:
        return PlatoModel(config)

    def sample_from_batch(self, batch: dict[str, Tensor]) -> InteractionSample:
        """Find the sampled frame's interaction in its window and draw tau(i), tau(-) and the goal inside it."""
        cfg = self.config
        if CONTACT not in batch:
            raise KeyError(f"PLATO's training batch needs {CONTACT!r} (the per-frame contact) to segment play")
        contact = batch[CONTACT].reshape(batch[CONTACT].shape[0], -1)
        found = interactions_from_windows(contact, batch[f"{CONTACT}_is_pad"], cfg.window_lookback, cfg.segmentation)
        windows = sample_interaction_windows(
            found.bounds,
            found.last_index,
            cfg.horizon,
            cfg.soft_boundary,
            pre_interaction_goal_from_own_window=cfg.pre_interaction_goal_from_own_window,
        )
        frames = {STATE: batch[STATE], ENV_STATE: batch[ENV_STATE], ACTION: batch[ACTION]}
        return InteractionSample(
            interaction=trajectory(frames, windows.interaction.index, windows.interaction.is_pad),
            pre_interaction=trajectory(frames, windows.pre_interaction.index, windows.pre_interaction.is_pad),
            goal=take(batch[ENV_STATE], windows.goal_index),
            pre_interaction_goal=take(batch[ENV_STATE], windows.pre_interaction_goal_index),
            weight=found.weight,
            diagnostics={
                "interaction_frac": (found.weight > 0).float().mean().item(),
                "truncated_frac": found.truncated.float().mean().item(),
            },
        )
