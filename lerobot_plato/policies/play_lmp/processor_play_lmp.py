from lerobot_plato.policies.common.processor import make_play_pre_post_processors
from lerobot_plato.policies.play_lmp.configuration_play_lmp import PlayLmpConfig


def make_play_lmp_pre_post_processors(config: PlayLmpConfig, dataset_stats=None):
    """LeRobot's default normalise/unnormalise pipeline, with the goal normalised like the object state."""
    return make_play_pre_post_processors(config, dataset_stats)
