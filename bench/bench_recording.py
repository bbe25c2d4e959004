"""Play-data generation speed: raw scripted stepping vs end-to-end recording, measured in one run.

1. raw: scripted play episodes generated on one core without writing anything (env + primitives);
2. recording, 1 worker: `record_scripted` end to end (LeRobotDataset writing, merge, metadata), frames/s;
3. recording, K workers: the same for the target size (default 540k frames = 15 h of Block2D play).

Ratios are against the raw stepping rate of the same run.

    .venv/bin/python bench/bench_recording.py --env block2d --frames 540000 --workers 2
"""

from __future__ import annotations

import argparse
import math
import shutil
import tempfile
import time
from pathlib import Path

from dataset_builders.scripted_play import play_episode, record_scripted
from eval_envs import make_play_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="block2d")
    parser.add_argument("--frames", type=int, default=540_000, help="target dataset size for the parallel run")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--raw-episodes", type=int, default=200)
    args = parser.parse_args()

    env = make_play_env(args.env)
    start, frames = time.perf_counter(), 0
    for seed in range(args.raw_episodes):
        episode = play_episode(env, seed)
        frames += len(episode) if episode is not None else 0
    raw = frames / (time.perf_counter() - start)
    frames_per_episode = frames / args.raw_episodes

    tmp = Path(tempfile.mkdtemp(prefix="bench_recording_"))
    try:
        one = record_scripted(args.env, args.raw_episodes, "local/bench1", tmp / "one", workers=1, show_progress=False)
        # 5 % more episodes than the raw sample's mean length asks for, so the dataset reaches the target size
        # (episode lengths vary with the primitives drawn)
        episodes = math.ceil(1.05 * args.frames / frames_per_episode)
        many = record_scripted(args.env, episodes, "local/benchk", tmp / "many", workers=args.workers,
                               show_progress=False)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    one_rate, many_rate = one.frames / one.seconds, many.frames / many.seconds
    print(f"{args.env}: {frames_per_episode:.0f} frames/episode")
    print(f"{'stage':<44}{'frames/s':>10}{'vs raw':>9}")
    print(f"{'raw scripted stepping, 1 core':<44}{raw:>10.0f}{1.0:>9.2f}")
    print(f"{'recording end to end, 1 worker':<44}{one_rate:>10.0f}{one_rate / raw:>9.2f}")
    label = f"recording end to end, {args.workers} workers"
    print(f"{label:<44}{many_rate:>10.0f}{many_rate / raw:>9.2f}")
    hours = many.frames / 10 / 3600
    print(f"\n{many.frames} frames ({hours:.1f} h of play) written in {many.seconds:.0f} s "
          f"({many.seconds / 60:.1f} min; goal: {args.frames} frames in <= 5 min"
          f"{'' if many.frames >= args.frames else ', TARGET SIZE NOT REACHED'})")


if __name__ == "__main__":
    main()
