"""Configuration fields shared by the three play policies (PLATO, Play-LMP, Play-GCBC).

Defaults are the paper's Table 1 for Block2D with scripted play and the authors' optimiser (Adam, lr 4e-4 at batch
1024, weight decay 5e-6, no gradient clipping, no schedule). Every field is settable as `--policy.<field>=...`.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field

from lerobot.configs import FeatureType, NormalizationMode, PolicyFeature, PreTrainedConfig
from lerobot.optim import AdamConfig

from lerobot_plato.columns import ACTION, CONTACT, ENV_STATE, GOAL, STATE

#: inputs the play policies read; `observation.contact` is a training label only, `observation.goal` comes from the
#: goal-conditioned env at evaluation (hindsight goals are taken from the data during training)
KNOWN_INPUTS = (STATE, ENV_STATE, GOAL, CONTACT)

VELOCITY_NAME = re.compile(r"velocity|(^|_)v[xyz]$")


def velocity_indices(proprio_names: list[str]) -> list[int]:
    """Positions of the robot-velocity dimensions among the proprio names (ego_vx, ee_velocity_y, ...)."""
    return [i for i, name in enumerate(proprio_names) if VELOCITY_NAME.search(name)]


@dataclass
class PlayPolicyConfig(PreTrainedConfig):
    """Fields every play policy has.

    Args:
        horizon: H, length in frames of every training window (2 s = 20 frames at 10 Hz for Block2D).
        replan_horizon: T <= H. At evaluation the latent plan (PLATO, Play-LMP) is recomputed from the prior and the
            policy's GRU state is reset every T steps (the reference's `replan_horizon` = `flush_horizon` = 20).
        policy_hidden_size: width of the policy GRU (2 layers) and of its MLP head.
        object_state_noise_std: std of Gaussian noise added to the (normalised) object-state inputs during training,
            the augmentation the paper uses for sim-to-real transfer (BlockReal); 0 disables it.
        policy_sees_velocity: whether the action decoder (the GRU policy) gets the robot's velocity. Off by default:
            the robot follows its target actions through a fixed P-law, so its velocity is a copy of the previous
            command and a decoder that sees it learns to continue whatever it is doing ("copycat"), which freezes
            it at rest at test time (measured on Block2D: PLATO push 3% with it, 95% without). The posterior and
            the prior still see the full robot state.
        policy_memory: whether the GRU policy carries its hidden state from step to step (within a window in
            training, between replans at test time). On by default, as in the paper. Off, each step runs the same
            GRU cells from a zero state, so the policy acts on the current state, goal and plan only and cannot
            extrapolate its own past motion (which the P-law makes visible in two consecutive positions); on
            Block2D it did not help (PLATO 10% vs 8% overall with the absolute-error loss; docs/decisions.md).
        proprio_velocity_indices: which `observation.state` dimensions are velocities; None = found from the
            dataset's dimension names (names containing "velocity", or vx, vy, vz alone or after an underscore).
        action_loss: "mse" (default) or "mae" (the paper's), on normalised actions. The absolute error's minimiser
            is the conditional *median*: where play data holds many "stay near here" labels (the tail of every
            setpoint approach) and few "go far" labels (the first step of each motion) in nearly the same state,
            the median is "stay", and the learned policies crawl (Block2D, 1.5k steps: Play-GCBC 4% with MAE,
            41% with MSE; see docs/decisions.md).
        optimizer_lr: Adam learning rate (the reference's 3.9e-7 per sample times batch 1024).
        optimizer_weight_decay: Adam L2 penalty (Adam's `weight_decay`, not AdamW's).
        optimizer_grad_clip_norm: gradient-norm clip used by `lerobot-train` and the fast trainer; the reference does
            not clip, so the default is large enough never to act.
        normalization_mapping: per-feature-type normalisation; all inputs and the action targets are z-normalised
            with dataset statistics (the goal uses the object-state statistics).
    """

    horizon: int = 20
    replan_horizon: int = 20
    policy_hidden_size: int = 64
    object_state_noise_std: float = 0.0
    policy_sees_velocity: bool = False
    policy_memory: bool = True
    proprio_velocity_indices: list[int] | None = None

    action_loss: str = "mse"
    optimizer_lr: float = 4e-4
    optimizer_weight_decay: float = 5e-6
    optimizer_grad_clip_norm: float = 1e6

    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "STATE": NormalizationMode.MEAN_STD,
            "ENV": NormalizationMode.MEAN_STD,
            "ACTION": NormalizationMode.MEAN_STD,
        }
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.horizon < 2:
            raise ValueError(f"--policy.horizon must be >= 2 frames (a window and its goal frame), got {self.horizon}")
        if not 1 <= self.replan_horizon <= self.horizon:
            raise ValueError(
                f"--policy.replan_horizon (T={self.replan_horizon}) must be between 1 and --policy.horizon "
                f"(H={self.horizon}): the policy was trained on windows of H frames, so a plan can be held for at "
                "most H steps"
            )
        if self.action_loss not in ("mse", "mae"):
            raise ValueError(f"--policy.action_loss must be 'mse' or 'mae', got {self.action_loss!r}")
        if self.object_state_noise_std < 0:
            raise ValueError(f"--policy.object_state_noise_std must be >= 0, got {self.object_state_noise_std}")

    # ----------------------------------------------------------------------------------------------- features
    @property
    def proprio_dim(self) -> int:
        return self.input_features[STATE].shape[0]

    @property
    def object_dim(self) -> int:
        return self.input_features[ENV_STATE].shape[0]

    @property
    def action_dim(self) -> int:
        return self.output_features[ACTION].shape[0]

    @property
    def squared_action_error(self) -> bool:
        """Whether the action loss is the squared error (`action_loss="mse"`) rather than the absolute error."""
        return self.action_loss == "mse"

    @property
    def policy_proprio_indices(self) -> list[int]:
        """The `observation.state` dimensions the action decoder sees."""
        hidden = set() if self.policy_sees_velocity else set(self.proprio_velocity_indices or [])
        return [i for i in range(self.proprio_dim) if i not in hidden]

    def set_dataset_feature_metadata(self, features: dict[str, dict]) -> None:
        """Called by LeRobot's `make_policy` with the dataset's features: find the velocity dimensions by name."""
        if self.proprio_velocity_indices is None:
            names = (features.get(STATE) or {}).get("names") or []
            self.proprio_velocity_indices = velocity_indices(list(names))
            if not names and not self.policy_sees_velocity:
                logging.warning("%s has no dimension names: no velocity is hidden from the policy", STATE)

    def validate_features(self) -> None:
        """Keep the state-based inputs, drop the contact label, add the goal; refuse anything else."""
        missing = [k for k in (STATE, ENV_STATE) if k not in self.input_features]
        if missing:
            raise ValueError(
                f"{self.type} needs the input features {STATE!r} (robot proprioception) and {ENV_STATE!r} "
                f"(object state); missing {missing}. Is this a play dataset recorded by lerobot-plato?"
            )
        unknown = [k for k in self.input_features if k not in KNOWN_INPUTS]
        if unknown:
            raise ValueError(
                f"{self.type} does not know the input feature(s) {unknown}: it uses state observations only "
                f"({STATE}, {ENV_STATE}, and {GOAL} at evaluation). Remove them from the dataset or rename them."
            )
        if ACTION not in self.output_features:
            raise ValueError(f"{self.type} needs an {ACTION!r} output feature; got {list(self.output_features)}")
        self.input_features.pop(CONTACT, None)
        object_shape = self.input_features[ENV_STATE].shape
        goal = self.input_features.get(GOAL)
        if goal is not None and tuple(goal.shape) != tuple(object_shape):
            raise ValueError(
                f"{GOAL!r} must have the object-state shape {tuple(object_shape)} (the goal is an object state), "
                f"got {tuple(goal.shape)}"
            )
        self.input_features[GOAL] = PolicyFeature(type=FeatureType.ENV, shape=tuple(object_shape))

    # ------------------------------------------------------------------------------------------- optimisation
    def get_optimizer_preset(self) -> AdamConfig:
        return AdamConfig(
            lr=self.optimizer_lr,
            weight_decay=self.optimizer_weight_decay,
            grad_clip_norm=self.optimizer_grad_clip_norm,
        )

    def get_scheduler_preset(self) -> None:
        return None

    @property
    def reward_delta_indices(self) -> None:
        return None


class FixedWindowsMixin:
    """Play-LMP / Play-GCBC under stock lerobot-train: H-frame windows starting at the sampled frame, all inside
    the episode (LeRobot's sampler skips the last H-1 frames of each episode)."""

    horizon: int

    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(self.horizon))

    @property
    def action_delta_indices(self) -> list[int]:
        return list(range(self.horizon))

    @property
    def drop_n_last_frames(self) -> int:
        return self.horizon - 1


@dataclass
class LatentPlanConfig(PlayPolicyConfig):
    """Fields of the latent-plan policies (Play-LMP and PLATO), defaults from Table 1 (Block2D, scripted play).

    Args:
        latent_dim: |z|, size of the latent plan / affordance.
        beta: weight of KL(posterior || prior) in the loss.
        posterior_hidden_size: hidden size per direction of the posterior's 2-layer bidirectional GRU (E-hidden).
        prior_width: width of the prior MLP's 3 hidden layers (E'-width).
        posterior_readout: "both_ends" (default: forward GRU output at the last frame + backward output at the first
            frame) or "last_step" (the authors' code, surprise S5: both directions read at the last frame).
    """

    latent_dim: int = 16
    beta: float = 1e-3
    posterior_hidden_size: int = 128
    prior_width: int = 128
    posterior_readout: str = "both_ends"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.posterior_readout not in ("both_ends", "last_step"):
            raise ValueError(
                f"--policy.posterior_readout must be 'both_ends' or 'last_step', got {self.posterior_readout!r}"
            )
        if self.beta < 0:
            raise ValueError(f"--policy.beta must be >= 0, got {self.beta}")
