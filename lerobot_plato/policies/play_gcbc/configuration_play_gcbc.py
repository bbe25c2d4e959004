"""Play-GCBC configuration: goal-conditioned behaviour cloning on fixed windows of play (Lynch et al., 2019)."""

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from lerobot_plato.policies.common.config import FixedWindowsMixin, PlayPolicyConfig


@PreTrainedConfig.register_subclass("play_gcbc")
@dataclass
class PlayGcbcConfig(FixedWindowsMixin, PlayPolicyConfig):
    """Play-GCBC: a 2-layer GRU policy over [proprio_t, objects_t, goal objects] with a 2-hidden-layer MLP head.

    Training windows are H frames drawn uniformly from play; the goal is the window's last object state (hindsight
    relabelling) and the loss is the action error (`action_loss`, MSE by default) of the normalised actions of the
    first H-1 frames.

    Args (besides the shared `PlayPolicyConfig` fields):
        policy_hidden_size: GRU and head width; the paper's Table 1 uses 128 for Block2D scripted play (256 for
            human play and the larger 3D envs).
    """

    policy_hidden_size: int = 128
