"""`lerobot-plato demo`: the whole pipeline in one command, on CPU, in about ten minutes.

play data (scripted, Block2D) -> PLATO and Play-LMP training (fast trainer) -> per-primitive evaluation with
`lerobot-eval` -> a report folder with the success table, the training curves and a t-SNE of the posterior latents
coloured by primitive (the paper's Figure 8), PLATO next to Play-LMP.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from lerobot_plato.benchmark import LABELS, evaluate, machine_description, train_subprocess


def last_logged_step(run_dir: Path) -> int:
    """The step of the last row of a run's train_log.csv (0 before the first row)."""
    log = run_dir / "train_log.csv"
    if not log.exists():
        return 0
    lines = log.read_text().strip().splitlines()
    return int(lines[-1].split(",")[0]) if len(lines) > 1 else 0


@dataclass
class DemoConfig:
    """Options of `lerobot-plato demo` (defaults sized for a 2-core CPU).

    Attributes:
        output_dir: report folder (README.md, plots), with the dataset and runs inside.
        episodes: scripted play episodes (400 ~ 2.5 h of play).
        steps: fast-trainer steps per method (batch 256).
        eval_episodes: lerobot-eval episodes per primitive.
        learning_rate: Adam learning rate of both runs; 2e-3 rather than the paper's 4e-4, which needs many
            more steps than a few CPU minutes allow (the benchmark uses the same).
        workers: recording processes.
    """

    output_dir: Path = Path("demo_output")
    episodes: int = 400
    steps: int = 1500
    batch_size: int = 256
    eval_episodes: int = 20
    learning_rate: float = 2e-3
    workers: int = 2


def run_demo(cfg: DemoConfig) -> Path:
    from concurrent.futures import ThreadPoolExecutor

    from dataset_builders.scripted_play import record_scripted
    from dataset_builders.summary import summarize

    from lerobot_plato.reporting import plot_latent_tsne, plot_training_curves

    start = time.perf_counter()
    out = cfg.output_dir
    dataset = out / "data" / "block2d_play"
    if not (dataset / "meta" / "info.json").exists():
        shutil.rmtree(dataset, ignore_errors=True)
        print(f"[1/4] recording {cfg.episodes} episodes of scripted Block2D play")
        record_scripted("block2d", cfg.episodes, "local/block2d_demo", dataset, seed=0, workers=cfg.workers)
    summary = summarize(dataset)
    methods = ("plato", "play_lmp")
    print(f"[2/4] training {' and '.join(LABELS[m] for m in methods)} side by side, {cfg.steps} steps each "
          f"(progress: {out / 'runs'}/<method>/train_log.csv)")

    def train_method(method: str) -> float:
        run = out / "runs" / method
        if (run / "checkpoints" / "last").exists():
            return 0.0
        shutil.rmtree(run, ignore_errors=True)
        return train_subprocess(method, dataset, run, cfg.steps, cfg.batch_size, threads=1,
                                policy_args=[f"--policy.optimizer_lr={cfg.learning_rate}"])

    with ThreadPoolExecutor(max_workers=len(methods)) as pool:
        futures = {m: pool.submit(train_method, m) for m in methods}
        with tqdm(total=len(methods) * cfg.steps, desc="train " + " + ".join(methods), unit="step") as bar:
            while not all(f.done() for f in futures.values()):
                time.sleep(1.0)
                bar.n = sum(last_logged_step(out / "runs" / m) for m in methods)
                bar.refresh()
            bar.n = bar.total
        minutes = {m: f.result() / 60 for m, f in futures.items()}
    checkpoints = {m: out / "runs" / m / "checkpoints" / "last" / "pretrained_model" for m in methods}
    results = {}
    print(f"[3/4] evaluating with lerobot-eval ({cfg.eval_episodes} episodes per primitive) and plotting")
    for method, checkpoint in checkpoints.items():
        results[method] = evaluate(checkpoint, "block2d", cfg.eval_episodes, cfg.eval_episodes, out / "eval" / method)
    print("[4/4] writing the report (training curves, t-SNE of the posterior latents)")
    curves = plot_training_curves({LABELS[m]: out / "runs" / m for m in checkpoints}, out / "training_curves.png")
    tsne = plot_latent_tsne({LABELS[m]: c for m, c in checkpoints.items()}, dataset, out / "latent_tsne.png")

    tasks = list(results["plato"]["success"])
    table = ["| method | " + " | ".join(tasks) + " | overall |", "|---" * (len(tasks) + 2) + "|"]
    for method, result in results.items():
        table.append(f"| {LABELS[method]} | " + " | ".join(f"{result['success'][t]:.0f}" for t in tasks)
                     + f" | {result['overall']:.1f} |")
    total = (time.perf_counter() - start) / 60
    report = out / "README.md"
    report.write_text("\n".join([
        "# lerobot-plato demo",
        "",
        f"Scripted Block2D play: {summary.episodes} episodes, {summary.frames} frames ({summary.hours:.1f} h), "
        f"{summary.interactions} interactions. Each method trained {cfg.steps} steps x batch {cfg.batch_size} "
        f"({', '.join(f'{LABELS[m]} {v:.1f} min' for m, v in minutes.items())}), then scored by `lerobot-eval "
        f"--env.type=plato_block2d --env.task=all` on {cfg.eval_episodes} episodes per primitive.",
        "",
        "## Success rate (%)",
        "",
        *table,
        "",
        "This is a short demo run; `lerobot-plato benchmark --env block2d` trains longer, on 3 seeds, and compares "
        "with the paper (bench/reports/block2d/).",
        "",
        "## Training curves",
        "",
        f"![training curves]({curves.name})",
        "",
        "## Posterior latents (t-SNE), coloured by primitive",
        "",
        f"![latents]({tsne.name})",
        "",
        f"Checkpoints: {', '.join(str(c) for c in checkpoints.values())}",
        "",
        f"Total time {total:.1f} min on {machine_description()}.",
        "",
    ]))
    return report
