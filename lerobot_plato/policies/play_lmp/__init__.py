from lerobot_plato.policies.play_lmp.configuration_play_lmp import PlayLmpConfig
from lerobot_plato.policies.play_lmp.modeling_play_lmp import PlayLmpPolicy
from lerobot_plato.policies.play_lmp.processor_play_lmp import make_play_lmp_pre_post_processors

__all__ = ["PlayLmpConfig", "PlayLmpPolicy", "make_play_lmp_pre_post_processors"]
