"""LeRobot plugin entry point.

LeRobot's CLIs (`lerobot-train`, `lerobot-eval`, ...) import every installed distribution whose name starts with
`lerobot_policy_`. Importing this module registers the project's policy types (`plato`, `play_lmp`, `play_gcbc`)
and env types (`plato_block2d`, ...) with LeRobot's config registries.
"""

from lerobot_plato.policies import *  # noqa: F401,F403  (registers the policy configs)
from eval_envs.lerobot_configs import *  # noqa: F401,F403  (registers the env configs)
