"""`lerobot-plato`: one CLI for the play-data, training and benchmark jobs of the project.

    lerobot-plato record-scripted --env block2d --episodes 400 --repo-id local/block2d_play --root data/block2d_play
    lerobot-plato info data/block2d_play
    lerobot-plato push --root data/block2d_play --repo-id local/block2d_play
    lerobot-plato train --policy plato --dataset data/block2d_play --steps 20000 --output-dir outputs/plato
    lerobot-plato benchmark --env block2d
    lerobot-plato demo
    lerobot-plato teleop --env block2d --repo-id local/human_play --root data/human_play
    lerobot-plato merge --roots data/block2d_play data/human_play --repo-id local/mixed --root data/mixed

Evaluation is LeRobot's own: `lerobot-eval --policy.path=<ckpt> --env.type=plato_block2d --env.task=all`.
Run `lerobot-plato <command> --help` for each command's options.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

COMMANDS: dict[str, type] = {}


def command(name: str, help_text: str, accepts_policy_args: bool = False):
    """Register a command class (with `add_arguments(parser)` and `run(args, policy_args) -> int`) under `name`.

    Commands with `accepts_policy_args` also take `--policy.<field>=<value>` options (any field of the policy's
    config, as with lerobot-train), passed to `run` as a list.
    """

    def wrap(cls):
        cls.help_text, cls.accepts_policy_args = help_text, accepts_policy_args
        COMMANDS[name] = cls
        return cls

    return wrap


def _env_names() -> list[str]:
    from eval_envs import PLAY_ENVS

    return sorted(PLAY_ENVS)


@command("record-scripted", "generate scripted play into a new LeRobotDataset")
class RecordScripted:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("--env", required=True, choices=_env_names(), help="play world")
        p.add_argument("--episodes", type=int, required=True, help="number of play episodes (3-5 primitives each)")
        p.add_argument("--repo-id", required=True, help="dataset repo id, e.g. local/block2d_play")
        p.add_argument("--root", required=True, help="new directory to write the dataset into")
        p.add_argument("--seed", type=int, default=0, help="episode i is generated from seed + i")
        p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel worker processes")
        p.add_argument(
            "--unbalanced",
            action="store_true",
            help="sample primitives as the reference code does (approach side first) instead of uniformly over the "
            "primitive names allowed at each state",
        )

    @staticmethod
    def run(args: argparse.Namespace, extra: list[str]) -> int:
        from dataset_builders.scripted_play import record_scripted
        from dataset_builders.summary import summarize

        result = record_scripted(
            args.env, args.episodes, args.repo_id, args.root, args.seed, args.workers, balanced=not args.unbalanced
        )
        print(
            f"wrote {result.episodes} episodes, {result.frames} frames in {result.seconds:.1f} s "
            f"({result.frames / result.seconds:.0f} frames/s) to {result.root}"
        )
        print(summarize(result.root).format())
        if result.error:
            print(f"recording stopped early; every finished episode was kept:\n{result.error}", file=sys.stderr)
            return 1
        return 0


@command("train", "train plato / play_lmp / play_gcbc with the fast in-memory trainer", accepts_policy_args=True)
class Train:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("--policy", required=True, choices=("plato", "play_lmp", "play_gcbc"))
        p.add_argument("--dataset", required=True, help="play dataset directory")
        p.add_argument("--output-dir", required=True, help="run directory (checkpoints, train_log.csv)")
        p.add_argument("--steps", type=int, default=20_000)
        p.add_argument("--batch-size", type=int, default=1024)
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("--log-freq", type=int, default=100)
        p.add_argument("--save-freq", type=int, default=5_000)
        p.add_argument("--resume", action="store_true", help="continue the run in --output-dir")
        p.add_argument("--device", default=None, help="cuda / cpu / ... (default: CUDA when available)")
        p.add_argument("--repo-id", default=None, help="dataset repo id recorded in the checkpoint")
        p.add_argument("--num-threads", type=int, default=None, help="torch CPU threads (default: torch's)")
        p.epilog = "Policy fields: --policy.<field>=<value>, e.g. --policy.horizon=20 --policy.beta=1e-3"

    @staticmethod
    def run(args: argparse.Namespace, policy_args: list[str]) -> int:
        from lerobot_plato.train import TrainConfig, train

        cfg = TrainConfig(
            policy=args.policy, dataset=args.dataset, output_dir=args.output_dir, steps=args.steps,
            batch_size=args.batch_size, seed=args.seed, log_freq=args.log_freq, save_freq=args.save_freq,
            resume=args.resume, device=args.device, repo_id=args.repo_id, num_threads=args.num_threads,
            policy_args=policy_args,
        )
        print(f"checkpoint: {train(cfg)}")
        return 0


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v]


@command(
    "benchmark",
    "reproduce the paper's results table: play data, 3 methods x seeds, lerobot-eval, report",
    accepts_policy_args=True,
)
class Benchmark:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        from lerobot_plato.benchmark import BenchmarkConfig

        d = BenchmarkConfig()
        p.add_argument("--env", default=d.env, choices=_env_names())
        p.add_argument("--dataset", default=None, help="reuse this play dataset instead of recording one")
        p.add_argument("--episodes", type=int, default=d.episodes, help="play episodes to record (2650 ~ 15 h)")
        p.add_argument("--methods", default=",".join(d.methods),
                       help="comma-separated: plato, play_lmp, play_gcbc, plato_pre, plato_r")
        p.add_argument("--seeds", default=",".join(map(str, d.seeds)))
        p.add_argument("--steps", type=int, default=d.steps)
        p.add_argument("--batch-size", type=int, default=d.batch_size)
        p.add_argument("--eval-episodes", type=int, default=d.eval_episodes, help="per primitive")
        p.add_argument("--eval-batch-size", type=int, default=d.eval_batch_size)
        p.add_argument("--false-contact", default="", help="e.g. 0.04,0.08,0.12 for the PLATO-FC rows")
        p.add_argument("--object-noise", type=float, default=0.0, help="object-state noise augmentation std")
        p.add_argument("--run-dir", default=None, help="default bench/runs/<env>")
        p.add_argument("--report-dir", default=None, help="default bench/reports/<env>")
        p.add_argument("--checkpoints-dir", default=None, help="default bench/checkpoints/<env>; 'none' to skip")
        p.add_argument("--workers", type=int, default=d.workers, help="recording processes")
        p.add_argument("--jobs", type=int, default=d.jobs, help="training/eval runs side by side")
        p.add_argument("--device", default=None)

    @staticmethod
    def run(args: argparse.Namespace, policy_args: list[str]) -> int:
        from pathlib import Path

        from lerobot_plato.benchmark import BenchmarkConfig, run_benchmark

        ckpts = args.checkpoints_dir or f"bench/checkpoints/{args.env}"
        cfg = BenchmarkConfig(
            env=args.env, run_dir=Path(args.run_dir or f"bench/runs/{args.env}"),
            report_dir=Path(args.report_dir or f"bench/reports/{args.env}"),
            checkpoints_dir=None if ckpts == "none" else Path(ckpts),
            dataset=Path(args.dataset) if args.dataset else None, episodes=args.episodes,
            methods=[m for m in args.methods.split(",") if m], seeds=[int(s) for s in args.seeds.split(",") if s],
            steps=args.steps, batch_size=args.batch_size, eval_episodes=args.eval_episodes,
            eval_batch_size=args.eval_batch_size, false_contact=_floats(args.false_contact),
            object_noise=args.object_noise, workers=args.workers, jobs=args.jobs, device=args.device,
            policy_args=policy_args,
        )
        print(f"report: {run_benchmark(cfg)}")
        return 0


@command("demo", "the main job: play data -> PLATO and Play-LMP training -> lerobot-eval -> report (~10 min, CPU)")
class Demo:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        from lerobot_plato.demo import DemoConfig

        d = DemoConfig()
        p.add_argument("--output-dir", default=str(d.output_dir))
        p.add_argument("--episodes", type=int, default=d.episodes)
        p.add_argument("--steps", type=int, default=d.steps)
        p.add_argument("--eval-episodes", type=int, default=d.eval_episodes, help="per primitive")
        p.add_argument("--workers", type=int, default=d.workers)

    @staticmethod
    def run(args: argparse.Namespace, policy_args: list[str]) -> int:
        from pathlib import Path

        from lerobot_plato.demo import DemoConfig, run_demo

        report = run_demo(DemoConfig(output_dir=Path(args.output_dir), episodes=args.episodes, steps=args.steps,
                                     eval_episodes=args.eval_episodes, workers=args.workers))
        print(f"report: {report}")
        return 0


@command("info", "summarise a play dataset")
class Info:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("root", help="dataset directory")

    @staticmethod
    def run(args: argparse.Namespace, extra: list[str]) -> int:
        from dataset_builders.summary import summarize

        print(summarize(args.root).format())
        return 0


@command("push", "place a dataset in the local hub cache (loadable by repo id offline), or push it to the Hub")
class Push:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("--root", required=True, help="dataset directory")
        p.add_argument("--repo-id", required=True, help="owner/name under which to make it available")
        p.add_argument("--to-hub", action="store_true", help="also push to the Hugging Face Hub (needs network)")
        p.add_argument("--private", action="store_true", help="with --to-hub: create a private repo")
        p.add_argument("--overwrite", action="store_true", help="replace an existing local cache entry")

    @staticmethod
    def run(args: argparse.Namespace, extra: list[str]) -> int:
        from dataset_builders.hub import push

        target = push(args.root, args.repo_id, to_hub=args.to_hub, private=args.private, overwrite=args.overwrite)
        print(f"LeRobotDataset({args.repo_id!r}) now loads {target}" + (" (and it is on the Hub)" if args.to_hub else ""))
        return 0


@command("teleop", "record human play with the keyboard into a LeRobotDataset (pygame window)")
class Teleop:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("--env", required=True, choices=_env_names(), help="play world")
        p.add_argument("--repo-id", required=True, help="dataset repo id, e.g. local/block2d_human")
        p.add_argument("--root", required=True, help="new dataset directory (or an existing one with --resume)")
        p.add_argument("--resume", action="store_true", help="append episodes to the existing dataset at --root")
        p.add_argument("--fps", type=int, default=None, help="dataset fps = control rate (default and only "
                       "accepted value: the env's, 10)")
        p.add_argument("--max-episode-seconds", type=float, default=None,
                       help="save the episode automatically after this much recorded time")
        p.add_argument("--seed", type=int, default=None, help="seed of the first reset (default: random)")
        p.epilog = ("Keys (Block2D): arrows move the ego target, g toggles the tether, Shift (held) is faster, "
                    "Enter/s saves the episode, Backspace/d discards it, Esc quits (the episode in progress is "
                    "discarded). See docs/teleop.md.")

    @staticmethod
    def run(args: argparse.Namespace, extra: list[str]) -> int:
        from dataset_builders.teleop import run_teleop

        try:
            result = run_teleop(args.env, args.repo_id, args.root, resume=args.resume, fps=args.fps,
                                max_episode_seconds=args.max_episode_seconds, seed=args.seed)
        except (OSError, ValueError) as e:  # refused --root / --resume / --fps, with the reason
            print(f"lerobot-plato teleop: {e}", file=sys.stderr)
            return 2
        how = "interrupted; " if result.interrupted else ""
        if result.dataset_episodes == 0:
            print(f"{how}no episode saved; nothing was written to {result.root}")
        else:
            print(f"{how}saved {result.episodes} episodes ({result.frames} frames) this session, discarded "
                  f"{result.discarded}; {result.root} holds {result.dataset_episodes} episodes")
        return 130 if result.interrupted else 0


@command("merge", "merge play datasets of the same env (e.g. scripted + human play) into a new LeRobotDataset")
class Merge:
    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("--roots", required=True, nargs="+", help="dataset directories to merge, in order")
        p.add_argument("--repo-id", required=True, help="repo id of the merged dataset, e.g. local/block2d_mixed")
        p.add_argument("--root", required=True, help="new directory to write the merged dataset into")

    @staticmethod
    def run(args: argparse.Namespace, extra: list[str]) -> int:
        from dataset_builders.merge import merge_play_datasets
        from dataset_builders.summary import summarize

        try:
            result = merge_play_datasets(args.roots, args.repo_id, args.root)
        except (OSError, ValueError) as e:  # missing / mismatched sources, existing --root
            print(f"lerobot-plato merge: {e}", file=sys.stderr)
            return 2
        print(f"merged {len(result.sources)} datasets: {result.episodes} episodes, {result.frames} frames -> "
              f"{result.root}")
        print(summarize(result.root).format())
        return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lerobot-plato", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="command")
    for name, cls in COMMANDS.items():
        cls.add_arguments(sub.add_parser(name, help=cls.help_text, description=cls.help_text))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    cls = COMMANDS[args.command]
    policy_args = [a for a in extra if a.startswith("--policy.")] if cls.accepts_policy_args else []
    unknown = [a for a in extra if a not in policy_args]
    if unknown:
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    return cls.run(args, policy_args)


if __name__ == "__main__":
    sys.exit(main())
