"""The three LeRobot policy types of the project (importing registers `plato`, `play_lmp`, `play_gcbc`)."""

from lerobot_plato.policies.plato import PlatoConfig, PlatoPolicy, make_plato_pre_post_processors
from lerobot_plato.policies.play_gcbc import PlayGcbcConfig, PlayGcbcPolicy, make_play_gcbc_pre_post_processors
from lerobot_plato.policies.play_lmp import PlayLmpConfig, PlayLmpPolicy, make_play_lmp_pre_post_processors

POLICY_TYPES = {"plato": PlatoPolicy, "play_lmp": PlayLmpPolicy, "play_gcbc": PlayGcbcPolicy}

__all__ = [
    "POLICY_TYPES",
    "PlatoConfig",
    "PlatoPolicy",
    "PlayGcbcConfig",
    "PlayGcbcPolicy",
    "PlayLmpConfig",
    "PlayLmpPolicy",
    "make_plato_pre_post_processors",
    "make_play_gcbc_pre_post_processors",
    "make_play_lmp_pre_post_processors",
]
