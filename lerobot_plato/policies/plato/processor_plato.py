from lerobot_plato.policies.common.processor import make_play_pre_post_processors
from lerobot_plato.policies.plato.configuration_plato import PlatoConfig


def make_plato_pre_post_processors(config: PlatoConfig, dataset_stats=None):
    """LeRobot's default normalise/unnormalise pipeline, with the goal normalised like the object state."""
    return make_play_pre_post_processors(config, dataset_stats)
