"""The 3D play worlds of PLATO on pybullet (headless DIRECT mode), with a Franka Panda at 10 Hz.

* `env.Block3DFlatEnv` (`plato/Block3DFlat-v0`): one random block on a walled table; push x4, top-rotate x2;
* `env.Block3DPlatformsEnv` (`plato/Block3DPlatforms-v0`): plus four edge platforms; push x4, lift-place x4;
* `env.Mug3DPlatformsEnv` (`plato/Mug3DPlatforms-v0`): a random `pybullet_data` mug; push x4, mug-rotate x2,
  lift-place x4;
* `playroom.Playroom3DEnv` (`plato/Playroom3D-v0`): block, drawer, cabinet door, 3 buttons; 13 primitives.

Modules: `robot` (Panda + joint-space end-effector controller), `controller` (the reference's online
P-step from action targets to a bounded setpoint), `scene` (physics settings, table, walls, platforms,
objects, camera), `env` (the shared `Bullet3DPlayEnv` and the one-object worlds), `primitives` (scripted
state-machine primitives and their samplers), `playroom`, `success` (per-primitive scores), `measure`
(primitive effect rates over many tries).
"""

from eval_envs.block3d.env import Block3DFlatEnv, Block3DPlatformsEnv, Bullet3DPlayEnv, Mug3DPlatformsEnv
from eval_envs.block3d.playroom import Playroom3DEnv

__all__ = ["Bullet3DPlayEnv", "Block3DFlatEnv", "Block3DPlatformsEnv", "Mug3DPlatformsEnv", "Playroom3DEnv"]
