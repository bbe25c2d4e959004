"""Control steps per second of the 3D play worlds on one core, against the bare pybullet stepping loop.

    .venv/bin/python bench/bench_block3d_envs.py [--steps 600] [--envs block3d_flat ...]

For each world: record the actions of scripted play (chained primitives, as data collection runs them), then

* env: replay them through `env.step` (controller, 24 physics sub-steps with contact checks, observation);
* env+primitives: scripted play itself (primitive logic + `env.step`), resets excluded;
* bare: `p.stepSimulation()` alone, 24 x per control step, in the same scene (robot motors holding);

and print steps/s (CPU time of this process, so other load on the machine matters less; wall-clock in
brackets) and env / bare as the overhead ratio. A reset (full deterministic rebuild) is timed separately.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as p

import eval_envs  # noqa: F401
from eval_envs import make_play_env
from eval_envs.block3d import scene
from eval_envs.block3d.controller import CONTROL_DT

ENVS = ("block3d_flat", "block3d_platforms", "mug3d_platforms", "playroom3d")
SUBSTEPS = int(round(CONTROL_DT / scene.PHYSICS_DT))


class Timer:
    def __enter__(self):
        self.cpu, self.wall = time.process_time(), time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.cpu = time.process_time() - self.cpu
        self.wall = time.perf_counter() - self.wall


def record_play(env, steps: int, seed: int) -> tuple[list[tuple[int, list[np.ndarray]]], float, float]:
    """Scripted play until `steps` env steps: [(reset seed, actions)], and the CPU / wall time of the steps."""
    episodes, total, cpu, wall = [], 0, 0.0, 0.0
    while total < steps:
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        actions: list[np.ndarray] = []
        with Timer() as t:
            for _ in range(int(rng.integers(3, 6))):
                primitive = env.sample_primitive(rng)
                if primitive is None:
                    break
                while not primitive.done and total + len(actions) < steps:
                    actions.append(primitive.act(env))
                    env.step(actions[-1])
        cpu, wall = cpu + t.cpu, wall + t.wall
        episodes.append((seed, actions))
        total += len(actions)
        seed += 1
    return episodes, cpu, wall


def bench(name: str, steps: int, seed: int = 0) -> dict[str, float]:
    env = make_play_env(name)
    with Timer() as reset_time:
        for s in range(5):
            env.reset(seed=seed + s)
    episodes, play_cpu, play_wall = record_play(env, steps, seed)
    n = sum(len(a) for _, a in episodes)
    env_cpu = env_wall = bare_cpu = bare_wall = 0.0
    for episode_seed, actions in episodes:
        env.reset(seed=episode_seed)
        with Timer() as t:
            for a in actions:
                env.step(a)
        env_cpu, env_wall = env_cpu + t.cpu, env_wall + t.wall
        env.reset(seed=episode_seed)
        with Timer() as t:
            for _ in range(len(actions) * SUBSTEPS):
                p.stepSimulation(physicsClientId=env.client)
        bare_cpu, bare_wall = bare_cpu + t.cpu, bare_wall + t.wall
    env.close()
    return {
        "steps": n,
        "env": n / env_cpu, "env_wall": n / env_wall,
        "play": n / play_cpu, "play_wall": n / play_wall,
        "bare": n / bare_cpu, "bare_wall": n / bare_wall,
        "reset_ms": 1000 * reset_time.cpu / 5,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--envs", nargs="*", default=list(ENVS))
    args = parser.parse_args()
    print(f"control steps/s on one core (CPU time; wall-clock in brackets), {SUBSTEPS} physics steps per control step")
    header = f"{'env':20s} {'steps':>6s} {'env.step':>16s} {'env+primitives':>16s} {'bare pybullet':>16s} {'env/bare':>9s} {'reset ms':>9s}"
    print(header)
    for name in args.envs:
        r = bench(name, args.steps)
        print(
            f"{name:20s} {r['steps']:6d} {r['env']:7.0f} ({r['env_wall']:6.0f}) {r['play']:7.0f} ({r['play_wall']:6.0f})"
            f" {r['bare']:7.0f} ({r['bare_wall']:6.0f}) {r['env'] / r['bare']:9.2f} {r['reset_ms']:9.1f}"
        )


if __name__ == "__main__":
    main()
