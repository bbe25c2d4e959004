"""Measure how often each scripted primitive of a 3D world achieves its named effect.

    python -m eval_envs.block3d.measure --env block3d_flat --episodes 100

Two kinds of starts, both "allowed starts" (states where `sample_primitive` returns the primitive):

* play: episodes of randint(3, 6) chained primitives sampled as in data collection (`name=None`), so starts
  include objects on platforms, turned, near walls, with the drawer / cabinet in any state;
* named: right after a reset, every primitive name is requested once (`name=...`), so rare names get tries.

A try counts as a success when `primitives.effect_achieved` (or the playroom's effect test) holds between
the object state before and after the primitive (pushed / lifted >= 2.5 cm in the named direction, turned
>= 12 deg and >= 15 deg quaternion angle in the named sense, drawer/cabinet moved, button pressed, ...).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

import eval_envs  # noqa: F401  (registers the gym ids)
from eval_envs import make_play_env


def run_primitive(env, primitive) -> tuple[np.ndarray, np.ndarray, int]:
    start = env.environment_state().copy()
    steps = 0
    while not primitive.done:
        env.step(primitive.act(env))
        steps += 1
    return start, env.environment_state().copy(), steps


def measure(env_name: str, episodes: int, seed: int = 0, named: bool = True) -> dict[str, list[bool]]:
    env = make_play_env(env_name)
    effect = env.primitive_effect_achieved
    results: dict[str, list[bool]] = defaultdict(list)
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        rng = np.random.default_rng(seed + episode)
        for _ in range(int(rng.integers(3, 6))):
            primitive = env.sample_primitive(rng)
            if primitive is None:
                break
            start, end, _ = run_primitive(env, primitive)
            results[primitive.name].append(bool(effect(primitive.name, start, end)))
        if named:
            for name in env.primitive_names:
                env.reset(seed=seed + episode)
                primitive = env.sample_primitive(rng, name=name)
                if primitive is None:
                    continue
                start, end, _ = run_primitive(env, primitive)
                results[f"{name}"].append(bool(effect(name, start, end)))
    env.close()
    return dict(results)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="block3d_flat")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--no-named", action="store_true")
    args = parser.parse_args()
    t0 = time.time()
    results = measure(args.env, args.episodes, args.seed, named=not args.no_named)
    print(f"{args.env}: {args.episodes} episodes in {time.time() - t0:.0f} s")
    for name in sorted(results):
        tries = results[name]
        print(f"  {name:28s} {sum(tries):4d}/{len(tries):4d} = {100.0 * sum(tries) / len(tries):5.1f} %")


if __name__ == "__main__":
    main()
