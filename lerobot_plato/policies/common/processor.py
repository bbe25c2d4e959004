"""Pre/post-processors shared by the three play policies: LeRobot's default pipeline, plus goal normalisation.

The goal (`observation.goal`, an object state) is not a dataset column: it is taken from the data's object states
during training and provided by the env at evaluation. It is normalised with the object-state statistics, which
are stored in the saved normaliser under the goal's key so that evaluation needs no dataset.
"""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline, make_default_pre_post_processors

from lerobot_plato.policies.common.config import ENV_STATE, GOAL, STATE, PlayPolicyConfig


def make_play_pre_post_processors(
    config: PlayPolicyConfig, dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    if STATE in config.input_features:
        config.validate_features()  # idempotent: drops the contact label, declares the goal
    stats = dict(dataset_stats) if dataset_stats is not None else None
    if stats is not None and ENV_STATE in stats:
        stats[GOAL] = dict(stats[ENV_STATE])
    return make_default_pre_post_processors(config, stats)
