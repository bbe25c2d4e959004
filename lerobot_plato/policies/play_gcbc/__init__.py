from lerobot_plato.policies.play_gcbc.configuration_play_gcbc import PlayGcbcConfig
from lerobot_plato.policies.play_gcbc.modeling_play_gcbc import PlayGcbcPolicy
from lerobot_plato.policies.play_gcbc.processor_play_gcbc import make_play_gcbc_pre_post_processors

__all__ = ["PlayGcbcConfig", "PlayGcbcPolicy", "make_play_gcbc_pre_post_processors"]
