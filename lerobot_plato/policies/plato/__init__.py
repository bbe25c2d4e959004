from lerobot_plato.policies.plato.configuration_plato import PlatoConfig
from lerobot_plato.policies.plato.modeling_plato import PlatoPolicy
from lerobot_plato.policies.plato.processor_plato import make_plato_pre_post_processors

__all__ = ["PlatoConfig", "PlatoPolicy", "make_plato_pre_post_processors"]
