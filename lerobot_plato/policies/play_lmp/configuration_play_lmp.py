"""Play-LMP configuration: latent motor plans learned from fixed windows of play (Lynch et al., 2019)."""

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from lerobot_plato.policies.common.config import FixedWindowsMixin, LatentPlanConfig


@PreTrainedConfig.register_subclass("play_lmp")
@dataclass
class PlayLmpConfig(FixedWindowsMixin, LatentPlanConfig):
    """Play-LMP on H-frame windows drawn uniformly from play, the goal being the window's last object state.

    posterior q(z | states of the window) (bidirectional GRU, states only, no actions);
    prior p(z | proprio_0, objects_0, goal) (MLP, 3 hidden layers);
    policy pi(a_t | proprio_t, objects_t, goal, z) (2-layer GRU + MLP head);
    loss = E(actions of the first H-1 frames) + beta * KL(q || p), z sampled from q in training,
    z = mean of the prior at evaluation.

    All fields are those of `LatentPlanConfig` / `PlayPolicyConfig`; the defaults are Table 1's Block2D values
    (H = 20, |z| = 16, beta = 1e-3, policy hidden 64, posterior hidden 128, prior width 128).
    """
