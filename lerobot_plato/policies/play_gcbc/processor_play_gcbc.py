from lerobot_plato.policies.common.processor import make_play_pre_post_processors
from lerobot_plato.policies.play_gcbc.configuration_play_gcbc import PlayGcbcConfig


def make_play_gcbc_pre_post_processors(config: PlayGcbcConfig, dataset_stats=None):
    """LeRobot's default normalise/unnormalise pipeline, with the goal normalised like the object state."""
    return make_play_pre_post_processors(config, dataset_stats)
