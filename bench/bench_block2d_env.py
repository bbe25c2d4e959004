"""Block2D speed on one core: the bare pymunk loop of this world vs `Block2DEnv.step` (scripted targets, and with
the play primitives acting).

    .venv/bin/python bench/bench_block2d_env.py [--steps 20000]

* bare pymunk: the world's space stepped 25 x 1/250 s per control step with the reference's Python speed-cap
  callback always installed and the ego velocity set directly (no env logic, no contact detection, no obs);
  also shown without the speed cap (pymunk's C integrator only: a lower bound on what pymunk costs);
* env.step, targets: `step()` with P-law targets that keep pushing / grabbing the block (mostly in contact);
* env.step + primitive: a play chain (`sample_primitive` -> `act` -> `step`, reset when the chain ends),
  counting the primitives' own time and the resets.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pymunk

from eval_envs.block2d import env as block2d
from eval_envs.block2d.env import Block2DEnv


def pin_to_one_core() -> str:
    if hasattr(os, "sched_setaffinity"):
        core = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {core})
        return f"pinned to core {core}"
    return "not pinned (no sched_setaffinity)"


def bench_bare_pymunk(steps: int, speed_cap: bool = True) -> float:
    env = Block2DEnv()
    env.reset(seed=0)
    world = block2d._World(env.world.layout)
    world.settle()
    space, ego, block = world.space, world.ego, world.block
    if not speed_cap:
        block.velocity_func = pymunk.Body.update_velocity
    start = time.perf_counter()
    for t in range(steps):
        if t % 200 == 0:
            ego.position = (block.position.x - 60.0, block.position.y)
        ego.velocity = (40.0 if (t // 10) % 2 == 0 else -40.0, 0.0)
        for _ in range(block2d.N_SUBSTEPS):
            space.step(block2d.SUB_DT)
    return steps / (time.perf_counter() - start)


def bench_env_targets(steps: int) -> tuple[float, float]:
    env = Block2DEnv()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    contacts = 0
    start = time.perf_counter()
    for t in range(steps):
        if t % 200 == 0:
            env.reset()
        bx, by = env.block_position
        phase = (t // 20) % 3
        if phase == 0:
            action = np.float32([bx + 30.0 * np.sign(np.sin(t / 7.0)), by, 0.0])
        elif phase == 1:
            action = np.float32([bx + rng.uniform(-40, 40), by + 60.0, 1.0])
        else:
            action = np.float32([bx - 30.0, by, 0.0])
        contacts += env.step(action)[4]["contact"]
    return steps / (time.perf_counter() - start), contacts / steps


def bench_env_primitives(steps: int) -> tuple[float, float]:
    env = Block2DEnv()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    primitive = None
    contacts = 0
    start = time.perf_counter()
    for _ in range(steps):
        while primitive is None or primitive.done:
            primitive = env.sample_primitive(rng)
            if primitive is None:
                env.reset()
        contacts += env.step(primitive.act(env))[4]["contact"]
    return steps / (time.perf_counter() - start), contacts / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20000, help="control steps per measurement")
    args = parser.parse_args()
    print(f"Block2D env speed, {args.steps} control steps each ({pin_to_one_core()})")
    bare = bench_bare_pymunk(args.steps)
    bare_uncapped = bench_bare_pymunk(args.steps, speed_cap=False)
    targets, targets_contact = bench_env_targets(args.steps)
    with_primitive, primitive_contact = bench_env_primitives(args.steps)
    print(f"  bare pymunk loop (25 sub-steps): {bare:9.0f} steps/s   1.00x")
    print(f"  ... without the speed cap      : {bare_uncapped:9.0f} steps/s   {bare_uncapped / bare:.2f}x")
    print(f"  env.step, scripted targets     : {targets:9.0f} steps/s   {targets / bare:.2f}x"
          f"   (in contact {targets_contact:.0%} of steps)")
    print(f"  env.step + primitive acting    : {with_primitive:9.0f} steps/s   {with_primitive / bare:.2f}x"
          f"   (in contact {primitive_contact:.0%} of steps)")


if __name__ == "__main__":
    main()
