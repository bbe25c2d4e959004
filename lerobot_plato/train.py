"""The fast trainer (`lerobot-plato train`): the whole dataset in memory, §4.2 sampling, LeRobot checkpoints.

Read top to bottom:

1. load the play dataset once (`load_play_table`) and build the policy exactly as `lerobot-train` does
   (`make_policy` from the dataset metadata, `make_pre_post_processors` with the dataset statistics);
2. normalise the whole frame table once with the policy's own preprocessor, and move it to the device;
3. every step, draw a batch of window positions (`InteractionSampler` for PLATO: uniform over interactions;
   `FixedWindowSampler` for Play-LMP/GCBC: uniform over windows), gather the frames by indexing the table, and take
   an Adam step on the policy's loss;
4. log to `<output_dir>/train_log.csv`, save LeRobot checkpoints (`checkpoints/<step>/pretrained_model` with config,
   weights, both processors and a model card; `training_state/` for resume) every `save_freq` steps and at the end.

It runs through Hugging Face Accelerate like `lerobot-train`, so `accelerate launch -m lerobot_plato.cli train ...`
spreads it over several GPUs or machines (each process samples its own batches; gradients are averaged). It picks
CUDA when present.
"""

from __future__ import annotations

import csv
import json
import logging
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from lerobot_plato.data import PlayTable, load_play_table
from lerobot_plato.policies.common.config import ACTION, ENV_STATE, STATE
from lerobot_plato.policies.common.policy import InteractionSample, WindowSample, take, trajectory
from lerobot_plato.sampling import FixedWindowSampler, InteractionSampler

logger = logging.getLogger(__name__)

POLICY_CHOICES = ("plato", "play_lmp", "play_gcbc")


@dataclass
class TrainConfig:
    """Options of the fast trainer (the policy's own fields go through `policy_args`, as `--policy.<field>=v`).

    Attributes:
        policy: policy type, one of plato, play_lmp, play_gcbc.
        dataset: play dataset directory (a LeRobotDataset v3.0 written by lerobot-plato).
        output_dir: run directory (checkpoints/, train_log.csv, train_config.json).
        steps: number of optimiser steps.
        batch_size: samples per step and process (the paper uses 1024).
        seed: seed of the model initialisation and of the sampling (process k uses seed + k).
        log_freq: steps between two rows of train_log.csv (and progress-bar updates).
        save_freq: steps between checkpoints (the last step is always saved).
        resume: continue the run in output_dir from its last checkpoint.
        device: "cuda", "cpu", ... (None: CUDA when available).
        repo_id: the dataset's repo id, recorded in the checkpoint (defaults to local/<dataset dir name>).
        num_threads: torch CPU threads (None: torch's default). On a small shared CPU, 1 thread per run and several
            runs side by side beat one run on all cores (OpenMP threads spin when a core is taken).
        policy_args: `--policy.<field>=<value>` overrides of the policy config.
    """

    policy: str
    dataset: Path
    output_dir: Path
    steps: int = 20_000
    batch_size: int = 1024
    seed: int = 0
    log_freq: int = 100
    save_freq: int = 5_000
    resume: bool = False
    device: str | None = None
    repo_id: str | None = None
    num_threads: int | None = None
    policy_args: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.dataset, self.output_dir = Path(self.dataset), Path(self.output_dir)
        if self.policy not in POLICY_CHOICES:
            raise ValueError(f"--policy must be one of {POLICY_CHOICES}, got {self.policy!r}")
        for name in ("steps", "batch_size", "log_freq", "save_freq"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(self, name)}")
        bad = [a for a in self.policy_args if not a.startswith("--policy.")]
        if bad:
            raise ValueError(f"unrecognized arguments {bad}: policy fields are passed as --policy.<field>=<value>")


def make_policy_config(policy_type: str, policy_args: list[str], device: str):
    """Parse `--policy.<field>=<value>` overrides into the policy's config dataclass."""
    import draccus
    from lerobot.configs import PreTrainedConfig

    cls = PreTrainedConfig.get_choice_class(policy_type)
    args = [a.replace("--policy.", "--", 1) for a in policy_args] + [f"--device={device}"]
    cfg = draccus.parse(cls, args=args, prog=f"lerobot-plato train --policy {policy_type}")
    cfg.push_to_hub = False
    return cfg


class FrameTable:
    """The normalised dataset on the training device; `sample(batch_size)` returns the policy's training sample."""

    def __init__(self, table: PlayTable, policy, preprocessor, device: torch.device):
        raw = {
            STATE: torch.from_numpy(table.state),
            ENV_STATE: torch.from_numpy(table.environment_state),
            ACTION: torch.from_numpy(table.action),
        }
        normalised = preprocessor(raw)  # the policy's own normaliser, applied once to every frame
        self.frames = {k: normalised[k].to(device).contiguous() for k in raw}
        cfg = policy.config
        self.config = cfg
        if cfg.type == "plato":
            self.sampler = InteractionSampler(
                table.contact, table.episode_from, table.episode_to, cfg.segmentation, device=device
            )
        else:
            self.sampler = FixedWindowSampler(table.episode_from, table.episode_to, cfg.horizon, device=device)

    def sample(self, batch_size: int) -> WindowSample | InteractionSample:
        cfg, f = self.config, self.frames
        if isinstance(self.sampler, InteractionSampler):
            w = self.sampler.sample(
                batch_size, cfg.horizon, cfg.soft_boundary,
                pre_interaction_goal_from_own_window=cfg.pre_interaction_goal_from_own_window,
            )
            return InteractionSample(
                interaction=trajectory(f, w.interaction.index, w.interaction.is_pad),
                pre_interaction=trajectory(f, w.pre_interaction.index, w.pre_interaction.is_pad),
                goal=take(f[ENV_STATE], w.goal_index),
                pre_interaction_goal=take(f[ENV_STATE], w.pre_interaction_goal_index),
            )
        w = self.sampler.sample(batch_size)
        return WindowSample(window=trajectory(f, w.index, w.is_pad), goal=take(f[ENV_STATE], w.index[:, -1]))


def save_checkpoint(run_dir: Path, step: int, total_steps: int, policy, preprocessor, postprocessor, optimizer,
                    train_config: TrainConfig) -> Path:
    """LeRobot's checkpoint layout: checkpoints/<step>/{pretrained_model, training_state}, checkpoints/last."""
    from lerobot.common.train_utils import get_step_checkpoint_dir, save_training_state, update_last_checkpoint

    checkpoint_dir = get_step_checkpoint_dir(run_dir, total_steps, step)
    pretrained = checkpoint_dir / "pretrained_model"
    policy.save_pretrained(pretrained)
    preprocessor.save_pretrained(pretrained)
    postprocessor.save_pretrained(pretrained)
    config = {k: str(v) if isinstance(v, Path) else v for k, v in asdict(train_config).items()}
    (pretrained / "fast_train_config.json").write_text(json.dumps({**config, "step": step}, indent=2))
    save_training_state(checkpoint_dir, step, optimizer)
    update_last_checkpoint(checkpoint_dir)
    return checkpoint_dir


def train(cfg: TrainConfig, show_progress: bool = True) -> Path:
    """Train and return the last checkpoint's `pretrained_model` directory."""
    from accelerate import Accelerator
    from lerobot.common.train_utils import load_training_state
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    if cfg.num_threads is not None:
        torch.set_num_threads(cfg.num_threads)
    device = cfg.device or ("cuda" if torch.cuda.is_available() else "cpu")
    accelerator = Accelerator(cpu=device == "cpu")
    device = accelerator.device
    run_dir = cfg.output_dir
    last = run_dir / "checkpoints" / "last"
    if cfg.resume and not last.exists():
        raise FileNotFoundError(f"--resume: no checkpoint at {last}")
    if not cfg.resume and (run_dir / "checkpoints").exists():
        raise FileExistsError(f"{run_dir} already holds a run; pass --resume to continue it or pick a new --output-dir")

    table = load_play_table(cfg.dataset)
    repo_id = cfg.repo_id or f"local/{cfg.dataset.name}"
    meta = LeRobotDatasetMetadata(repo_id, root=cfg.dataset)
    if cfg.resume:
        from lerobot.configs import PreTrainedConfig

        policy_cfg = PreTrainedConfig.from_pretrained(last / "pretrained_model")
        policy_cfg.pretrained_path = last / "pretrained_model"
        policy_cfg.device = str(device)
    else:
        policy_cfg = make_policy_config(cfg.policy, cfg.policy_args, str(device))

    torch.manual_seed(cfg.seed)
    policy = make_policy(policy_cfg, ds_meta=meta)
    preprocessor, postprocessor = make_pre_post_processors(
        policy_cfg, pretrained_path=policy_cfg.pretrained_path, dataset_stats=meta.stats
    )
    optimizer = policy_cfg.get_optimizer_preset().build(policy.get_optim_params())
    start_step = 0
    if cfg.resume:
        start_step, optimizer, _ = load_training_state(last, optimizer, None)
    else:
        torch.manual_seed(cfg.seed + accelerator.process_index)
    frames = FrameTable(table, policy, preprocessor, device)
    policy.train()
    policy, optimizer = accelerator.prepare(policy, optimizer)
    unwrapped = accelerator.unwrap_model(policy)
    grad_clip = policy_cfg.get_optimizer_preset().grad_clip_norm

    run_dir.mkdir(parents=True, exist_ok=True)
    log_path = run_dir / "train_log.csv"
    log_file = log_path.open("a", newline="")
    writer = None
    sums: dict[str, float] = {}
    count, data_time, step_time, window_start = 0, 0.0, 0.0, time.perf_counter()
    bar = tqdm(total=cfg.steps, initial=start_step, desc=f"train {policy_cfg.type}", unit="step",
               disable=not (show_progress and accelerator.is_main_process))
    for step in range(start_step + 1, cfg.steps + 1):
        t0 = time.perf_counter()
        sample = frames.sample(cfg.batch_size)
        t1 = time.perf_counter()
        loss, logs = policy(sample)
        optimizer.zero_grad(set_to_none=True)
        accelerator.backward(loss)
        grad_norm = accelerator.clip_grad_norm_(policy.parameters(), grad_clip)
        optimizer.step()
        data_time += t1 - t0
        step_time += time.perf_counter() - t0
        for k, v in {"loss": loss.item(), "grad_norm": float(grad_norm), **logs}.items():
            sums[k] = sums.get(k, 0.0) + v
        count += 1
        if step % cfg.log_freq == 0 or step == cfg.steps:
            elapsed = time.perf_counter() - window_start
            row = {"step": step, **{k: v / count for k, v in sums.items()},
                   "samples_per_s": count * cfg.batch_size * accelerator.num_processes / elapsed,
                   "data_fraction": data_time / max(step_time, 1e-9)}
            if accelerator.is_main_process:
                if writer is None:
                    writer = csv.DictWriter(log_file, fieldnames=list(row))
                    if log_path.stat().st_size == 0:
                        writer.writeheader()
                writer.writerow(row)
                log_file.flush()
            bar.set_postfix(loss=f"{row['loss']:.4f}", sps=f"{row['samples_per_s']:.0f}")
            sums, count, data_time, step_time, window_start = {}, 0, 0.0, 0.0, time.perf_counter()
        bar.update(1)
        if (step % cfg.save_freq == 0 or step == cfg.steps) and accelerator.is_main_process:
            save_checkpoint(run_dir, step, cfg.steps, unwrapped, preprocessor, postprocessor, optimizer, cfg)
        accelerator.wait_for_everyone()
    bar.close()
    log_file.close()
    return run_dir / "checkpoints" / "last" / "pretrained_model"


def load_train_log(run_dir: Path | str) -> dict[str, np.ndarray]:
    """The run's train_log.csv as columns of floats."""
    with (Path(run_dir) / "train_log.csv").open() as f:
        rows = list(csv.DictReader(f))
    return {k: np.asarray([float(r[k]) for r in rows]) for k in rows[0]} if rows else {}
