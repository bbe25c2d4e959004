"""select_action latency at batch 1 on one CPU thread: PLATO (and the baselines) vs LeRobot's ACT, same run.

Same observation size for all (Block2D: state 5, object state 8, goal 8 where used; action 3). ACT is built
state-only (no vision backbone, LeRobot's default architecture otherwise, ~40 M parameters) and timed per model call
(`n_action_steps=1`, i.e. a fresh chunk every step), plus amortised over its default 100-step action queue.
The play policies are timed over whole replanning cycles (the prior runs once every T = 20 steps).

    .venv/bin/python bench/bench_select_action.py
"""

from __future__ import annotations

import argparse
import platform
import time

import torch
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.policies.act.configuration_act import ACTConfig
from lerobot.policies.act.modeling_act import ACTPolicy

from lerobot_plato.policies import PlatoConfig, PlatoPolicy, PlayGcbcConfig, PlayGcbcPolicy, PlayLmpConfig, PlayLmpPolicy

STATE, ENV, GOAL, ACTION = "observation.state", "observation.environment_state", "observation.goal", "action"


def features():
    inputs = {STATE: PolicyFeature(FeatureType.STATE, (5,)), ENV: PolicyFeature(FeatureType.ENV, (8,))}
    return inputs, {ACTION: PolicyFeature(FeatureType.ACTION, (3,))}


def time_per_call(policy, batch, calls: int, warmup: int = 20) -> float:
    policy.eval()
    with torch.inference_mode():
        for _ in range(warmup):
            policy.select_action(batch)
        policy.reset()
        start = time.perf_counter()
        for _ in range(calls):
            policy.select_action(batch)
        return (time.perf_counter() - start) / calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=2000, help="select_action calls per play policy")
    parser.add_argument("--act-calls", type=int, default=200)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    batch = {STATE: torch.randn(1, 5), ENV: torch.randn(1, 8), GOAL: torch.randn(1, 8)}

    inputs, outputs = features()
    act_cfg = ACTConfig(input_features=dict(inputs), output_features=dict(outputs), device="cpu",
                        pretrained_backbone_weights=None, n_action_steps=1)
    act = ACTPolicy(act_cfg)
    act_call = time_per_call(act, {k: v for k, v in batch.items() if k != GOAL}, args.act_calls, warmup=5)
    act_queue_cfg = ACTConfig(input_features=dict(inputs), output_features=dict(outputs), device="cpu",
                              pretrained_backbone_weights=None)
    act_queue = ACTPolicy(act_queue_cfg)
    act_queue.load_state_dict(act.state_dict())
    act_amortised = time_per_call(act_queue, {k: v for k, v in batch.items() if k != GOAL}, 1000, warmup=5)
    act_params = sum(p.numel() for p in act.parameters())

    rows = []
    for name, cls, cfg_cls in (("PLATO", PlatoPolicy, PlatoConfig), ("Play-LMP", PlayLmpPolicy, PlayLmpConfig),
                               ("Play-GCBC", PlayGcbcPolicy, PlayGcbcConfig)):
        inputs, outputs = features()
        policy = cls(cfg_cls(input_features=inputs, output_features=outputs, device="cpu"))
        seconds = time_per_call(policy, batch, args.calls)
        rows.append((name, seconds, sum(p.numel() for p in policy.parameters())))

    print(f"machine: {platform.processor() or platform.machine()}, torch {torch.__version__}, 1 thread, batch 1")
    print(f"{'policy':<34}{'params':>12}{'ms/call':>10}{'ACT/this':>10}")
    print(f"{'ACT (model every step)':<34}{act_params:>12,}{act_call * 1e3:>10.3f}{1.0:>10.1f}")
    print(f"{'ACT (default 100-step queue)':<34}{act_params:>12,}{act_amortised * 1e3:>10.3f}"
          f"{act_call / act_amortised:>10.1f}")
    for name, seconds, params in rows:
        print(f"{name + ' (T=20 replanning)':<34}{params:>12,}{seconds * 1e3:>10.3f}{act_call / seconds:>10.1f}")
    plato = rows[0][1]
    print(f"\nPLATO select_action = 1/{act_call / plato:.0f} of ACT's per-call latency (goal: <= 1/30)")


if __name__ == "__main__":
    main()
