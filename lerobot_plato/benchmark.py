"""`lerobot-plato benchmark`: the paper's results table, reproduced end to end with this project's own numbers.

1. generate scripted play (or reuse `--dataset`);
2. train every method x seed with the fast trainer (`lerobot_plato.train`);
3. score every checkpoint with LeRobot's own `lerobot-eval` on `--env.task=all` (N episodes per primitive);
4. write a markdown report: mean(std-err) over seeds per primitive beside the paper's numbers, with dataset size,
   steps, wall time and machine; training curves; the best checkpoint of each method is copied (with a filled
   model card) to `bench/checkpoints/<env>/<method>/`.

Every stage is resumable: finished training runs and evaluations found in the run directory are reused.
Ablations through the same command: `--methods plato_pre,plato_r` (Table 2's PLATO-PRE and PLATO-R rows),
`--false-contact 0.04,0.08,0.12` (Table 3), `--object-noise STD` (the object-state noise augmentation the paper
uses for sim-to-real transfer; the real robot is out of reach here, so these rows show its cost in simulation).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

def _table(columns: list[str], rows: dict[str, list]) -> dict[str, dict[str, tuple[float, float | None]]]:
    """{method: {primitive: (mean, std-err)}} from a paper table given column by column."""
    return {m: {c: (v if isinstance(v, tuple) else (v, None)) for c, v in zip(columns, vals, strict=True)}
            for m, vals in rows.items()}


# The paper's success rates in %, mean(std-err) over 3 seeds (Tables 2-7; Table 3 rows are single seeds).
PAPER = {
    "block2d": _table(
        ["push_left", "push_right", "pull_left", "pull_right", "lift", "tip", "side_rotate"],
        {
            "play_gcbc": [(74.4, 4.4), (84.5, 2.9), (30.0, 4.8), (18.6, 3.4), (47.8, 2.6), (72.8, 3.8), (37.3, 1.0)],
            "play_lmp": [(87.5, 1.5), (89.9, 1.0), (36.5, 8.5), (17.9, 4.0), (42.0, 2.6), (81.0, 2.0), (29.0, 2.7)],
            "plato_r": [(83.9, 4.0), (86.6, 6.12), (25.4, 4.5), (38.1, 0.5), (50.2, 4.0), (79.4, 2.6), (44.2, 2.7)],
            "plato_pre": [(95.9, 1.9), (95.7, 1.0), (66.0, 11.9), (67.1, 7.4), (80.9, 7.1), (84.3, 1.6), (59.0, 0.9)],
            "plato": [(99.1, 0.5), (98.8, 1.2), (69.0, 3.8), (81.4, 3.0), (71.5, 2.3), (86.9, 3.6), (73.8, 1.0)],
            "plato_fc4": [100, 95.9, 61.3, 57.0, 78.4, 93.0, 68.3],
            "plato_fc8": [97.0, 96.7, 35.0, 65.6, 80.4, 95.6, 48.7],
            "plato_fc12": [94.8, 100, 61.5, 10.1, 60.8, 92.3, 63.6],
        },
    ),
    "block3d_flat": _table(  # Table 4; Rotate(+) = counter-clockwise seen from above = top_rotate_left
        ["push_forward", "push_left", "push_backward", "push_right", "top_rotate_left", "top_rotate_right"],
        {
            "play_gcbc": [(71.3, 3.0), (65.7, 10.0), (57.5, 11.2), (50.1, 7.8), (53.7, 2.6), (42.4, 1.9)],
            "play_lmp": [(68.0, 4.5), (63.0, 4.4), (50.6, 2.3), (28.0, 9.0), (39.6, 3.2), (40.7, 3.4)],
            "plato": [(77.4, 4.3), (89.4, 5.5), (74.0, 4.7), (84.0, 5.0), (83.3, 4.4), (78.6, 6.7)],
        },
    ),
    "block3d_platforms": _table(  # Table 5
        ["push_forward", "push_left", "push_backward", "push_right", "lift_forward", "lift_left", "lift_backward",
         "lift_right"],
        {
            "play_gcbc": [(95.5, 1.5), (69.7, 10.4), (81.8, 6.7), (83.4, 5.6), (18.2, 10), (40.8, 11.4), (31.9, 2.3),
                          (24.6, 9.8)],
            "play_lmp": [(84.7, 7.3), (85.3, 3.4), (90, 2.9), (91.2, 2.6), (47.2, 5.6), (55.1, 4.6), (48.6, 10.9),
                         (51.8, 13.6)],
            "plato": [(98.3, 0.4), (97.2, 1.4), (97.8, 2.2), (99.7, 0.3), (75.6, 1.9), (94.0, 2.0), (81.0, 1.1),
                      (92.8, 1.7)],
        },
    ),
    "mug3d_platforms": _table(  # Table 6 (first block)
        ["push_forward", "push_left", "push_backward", "push_right", "mug_rotate_left", "mug_rotate_right",
         "lift_forward", "lift_left", "lift_backward", "lift_right"],
        {
            "play_gcbc": [(83.7, 1.3), (91.3, 1.5), (86.3, 5.4), (93.0, 2.5), (78.7, 5.8), (81.0, 0.6), (11.1, 6.4),
                          (27.7, 2.7), (4.4, 2.5), (20.6, 1.3)],
            "play_lmp": [(85.0, 2.6), (87.6, 3.8), (89.9, 0.6), (90.6, 3.1), (51.3, 5.2), (63.3, 3.2), (59.3, 5.8),
                         (74.3, 4.7), (51.7, 6.6), (64.8, 5.3)],
            "plato": [(94.7, 0.9), (92.0, 2.1), (97.2, 1.0), (98.7, 0.7), (81.3, 2.5), (86.3, 6.1), (81.7, 0.3),
                      (84.3, 3.0), (76.7, 10), (85.2, 3.6)],
        },
    ),
    "playroom3d": _table(  # Table 7 (the paper's buttons 1 and 2 are our button_press_1 and _2)
        ["push_left", "push_right", "cabinet_open", "cabinet_close", "drawer_open", "drawer_close", "to_cabinet",
         "to_drawer", "from_cabinet", "from_drawer", "button_press_1", "button_press_2"],
        {
            "play_gcbc": [(29.1, 3.5), (52.9, 4.0), (47.7, 21.4), (1.2, 1.2), (86.7, 6.4), (22.5, 11), (52.2, 12),
                          (60.6, 10), (6.3, 4.1), (3.7, 0.3), (68.7, 11), (66.7, 18)],
            "play_lmp": [(25.5, 2.5), (60.3, 10.5), (61.2, 8.3), (0, 0), (65.3, 13), (27.2, 13), (34.7, 6.2),
                         (45.5, 7.1), (1.0, 1.0), (19.7, 6.5), (63.2, 9.2), (42.3, 13)],
            "plato": [(76.3, 15), (66.7, 15), (100, 0), 78.7, (100, 0), (100, 0), (77.3, 3.7), (60.4, 2.0),
                      (11.7, 1.8), (58.3, 3.5), (70.9, 2.1), (100, 0)],
        },
    ),
}

#: method name -> (policy type, extra --policy.* arguments)
METHODS: dict[str, tuple[str, list[str]]] = {
    "plato": ("plato", []),
    "plato_pre": ("plato", ["--policy.posterior_includes_pre_interaction=true"]),
    "plato_r": ("plato", ["--policy.prior_includes_proprio=true"]),
    "play_lmp": ("play_lmp", []),
    "play_gcbc": ("play_gcbc", []),
}

def _table1(horizon_s: dict[str, float], hidden: dict[str, int], beta: dict[str, float], latent: int,
            posterior: int, prior: int) -> dict[str, list[str]]:
    """Table 1 hyperparameters of one 3D env as --policy.* arguments per method (H in seconds, 10 Hz)."""
    out = {}
    for method in ("play_gcbc", "play_lmp", "plato"):
        args = [f"--policy.horizon={round(10 * horizon_s[method])}", f"--policy.policy_hidden_size={hidden[method]}"]
        if method != "play_gcbc":
            args += [f"--policy.beta={beta[method]}", f"--policy.latent_dim={latent}",
                     f"--policy.posterior_hidden_size={posterior}", f"--policy.prior_width={prior}"]
        if method == "plato":
            args.append("--policy.max_contact_len=100")  # the 3D segmentation limit
        out[method] = args
    return out


_H4 = {"play_gcbc": 4, "play_lmp": 4, "plato": 4}
#: the paper's Table 1 per env and method (Block2D: the policies' own defaults)
TABLE1: dict[str, dict[str, list[str]]] = {
    "block2d": {},
    "block3d_flat": _table1(_H4, {"play_gcbc": 128, "play_lmp": 128, "plato": 128},
                            {"play_lmp": 1e-3, "plato": 1e-4}, 64, 128, 256),
    "block3d_platforms": _table1({**_H4, "plato": 3}, {"play_gcbc": 128, "play_lmp": 128, "plato": 128},
                                 {"play_lmp": 1e-4, "plato": 1e-4}, 64, 128, 256),
    "mug3d_platforms": _table1(_H4, {"play_gcbc": 256, "play_lmp": 256, "plato": 256},
                               {"play_lmp": 1e-4, "plato": 1e-4}, 64, 256, 256),
    "playroom3d": _table1(_H4, {"play_gcbc": 256, "play_lmp": 256, "plato": 256},
                          {"play_lmp": 1e-3, "plato": 1e-4}, 64, 256, 256),
}

#: where each env's numbers are in the paper
PAPER_TABLES = {"block2d": "Tables 2-3", "block3d_flat": "Table 4", "block3d_platforms": "Table 5",
                "mug3d_platforms": "Table 6", "playroom3d": "Table 7"}

LABELS = {"plato": "PLATO", "plato_pre": "PLATO-PRE", "plato_r": "PLATO-R", "play_lmp": "Play-LMP",
          "play_gcbc": "Play-GCBC"}


@dataclass
class BenchmarkConfig:
    """Options of `lerobot-plato benchmark`.

    Attributes:
        env: play world.
        run_dir: where datasets, runs and evaluations go (large; not committed).
        report_dir: where the report (markdown + plots) is written (committed).
        checkpoints_dir: where the best checkpoint of each method is copied (None: not copied).
        dataset: an existing play dataset to reuse (otherwise one is recorded into run_dir).
        episodes: play episodes to record (2650 ~ 15 h of Block2D play, the paper's amount).
        methods: methods to train (keys of METHODS).
        seeds: training seeds per method.
        steps, batch_size: fast-trainer budget per run.
        eval_episodes: lerobot-eval episodes per primitive.
        eval_batch_size: vector-env size of lerobot-eval.
        false_contact: fractions of fake interactions for PLATO-FC rows (one seed each, as in the paper).
        object_noise: std (in units of the dataset's per-dimension object-state std) of the Gaussian noise added to
            the object-state inputs during training (the paper's augmentation for sim-to-real transfer, BlockReal);
            adds PLATO and Play-LMP rows "_noise" (one seed), evaluated in simulation like the others.
        workers: processes for the dataset recording.
        jobs: training/evaluation runs side by side (each on one CPU thread when training on the CPU).
        device: training device (None: CUDA if available).
        policy_args: extra `--policy.<field>=<value>` for every run (after the Table 1 values).
    """

    env: str = "block2d"
    run_dir: Path = Path("bench/runs/block2d")
    report_dir: Path = Path("bench/reports/block2d")
    checkpoints_dir: Path | None = Path("bench/checkpoints/block2d")
    dataset: Path | None = None
    episodes: int = 2650
    methods: list[str] = field(default_factory=lambda: ["plato", "play_lmp", "play_gcbc"])
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    steps: int = 8000
    batch_size: int = 256
    eval_episodes: int = 100
    eval_batch_size: int = 50
    false_contact: list[float] = field(default_factory=list)
    object_noise: float = 0.0
    workers: int = 2
    jobs: int = 2
    device: str | None = None
    policy_args: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown:
            raise ValueError(f"unknown --methods {unknown}; expected some of {sorted(METHODS)}")


@dataclass
class Run:
    """One training run and its evaluation."""

    name: str  # row of the table, e.g. "plato", "plato_fc8"
    policy_type: str
    seed: int
    policy_args: list[str]
    dataset: Path

    @property
    def key(self) -> str:
        return f"{self.name}_seed{self.seed}"


def _python_bin(name: str) -> str:
    return str(Path(sys.executable).with_name(name))


def record_dataset(cfg: BenchmarkConfig) -> Path:
    from dataset_builders.scripted_play import record_scripted

    if cfg.dataset is not None:
        return cfg.dataset
    root = cfg.run_dir / "data" / "play"
    if not (root / "meta" / "info.json").exists():
        shutil.rmtree(root, ignore_errors=True)
        record_scripted(cfg.env, cfg.episodes, f"local/{cfg.env}_play", root, seed=0, workers=cfg.workers)
    return root


def plan_runs(cfg: BenchmarkConfig, dataset: Path) -> list[Run]:
    from dataset_builders.false_contact import add_false_contacts

    runs = []
    table1 = TABLE1.get(cfg.env, {})
    for method in cfg.methods:
        policy_type, args = METHODS[method]
        args = [*table1.get(policy_type, []), *args, *cfg.policy_args]
        runs += [Run(method, policy_type, seed, args, dataset) for seed in cfg.seeds]
    for fraction in cfg.false_contact:
        name = f"plato_fc{round(fraction * 100)}"
        root = cfg.run_dir / "data" / name
        if not (root / "meta" / "info.json").exists():
            shutil.rmtree(root, ignore_errors=True)
            add_false_contacts(dataset, root, fraction, seed=0, repo_id=f"local/{name}")
        runs.append(Run(name, "plato", cfg.seeds[0], [*table1.get("plato", []), *cfg.policy_args], root))
    if cfg.object_noise > 0:
        noise = [f"--policy.object_state_noise_std={cfg.object_noise}"]
        for method in ("plato", "play_lmp"):
            args = [*table1.get(method, []), *cfg.policy_args, *noise]
            runs.append(Run(f"{method}_noise", method, cfg.seeds[0], args, dataset))
    return runs


def train_subprocess(policy_type: str, dataset: Path, out: Path, steps: int, batch_size: int, seed: int = 0,
                     policy_args: list[str] = (), device: str | None = None, threads: int | None = None) -> float:
    """Run `lerobot-plato train` in a subprocess (log in <out>/train_stdout.log); returns its wall time."""
    out.mkdir(parents=True, exist_ok=True)
    cmd = [
        _python_bin("lerobot-plato"), "train", "--policy", policy_type, "--dataset", str(dataset),
        "--output-dir", str(out), "--steps", str(steps), "--batch-size", str(batch_size), "--seed", str(seed),
        "--log-freq", str(max(steps // 100, 1)), "--save-freq", str(steps),
        *(["--device", device] if device else []), *(["--num-threads", str(threads)] if threads else []),
        *policy_args,
    ]
    start = time.perf_counter()
    with (out / "train_stdout.log").open("w") as log:
        result = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    if result.returncode != 0:
        raise RuntimeError(f"training in {out} failed; see {out / 'train_stdout.log'}")
    return time.perf_counter() - start


def train_run(cfg: BenchmarkConfig, run: Run) -> tuple[Path, float]:
    """Train (or reuse) one run; returns its final pretrained_model and the wall time of its training."""
    out = cfg.run_dir / "runs" / run.key
    done = out / "done.json"
    checkpoint = out / "checkpoints" / "last" / "pretrained_model"
    if done.exists():
        return checkpoint, json.loads(done.read_text())["seconds"]
    shutil.rmtree(out, ignore_errors=True)
    on_cpu = cfg.device in (None, "cpu") and not _cuda_available()
    seconds = train_subprocess(run.policy_type, run.dataset, out, cfg.steps, cfg.batch_size, run.seed,
                               run.policy_args, cfg.device, threads=1 if cfg.jobs > 1 and on_cpu else None)
    done.write_text(json.dumps({"seconds": seconds}))
    return checkpoint, seconds


def _cuda_available() -> bool:
    import torch

    return torch.cuda.is_available()


def evaluate(checkpoint: Path, env: str, n_episodes: int, batch_size: int, output_dir: Path,
             extra_args: list[str] = (), seed: int = 100_000) -> dict:
    """Score a checkpoint with `lerobot-eval` on every primitive; returns {"success": {primitive: %}, ...}."""
    info_path = output_dir / "eval_info.json"
    if not info_path.exists():
        shutil.rmtree(output_dir, ignore_errors=True)
        cmd = [
            _python_bin("lerobot-eval"), f"--policy.path={checkpoint}", "--policy.device=cpu",
            f"--env.type=plato_{env}", "--env.task=all", f"--eval.n_episodes={n_episodes}",
            f"--eval.batch_size={min(batch_size, n_episodes)}", "--eval.use_async_envs=false", f"--seed={seed}",
            f"--output_dir={output_dir}",
            *extra_args,
        ]
        env_vars = {**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
        result = subprocess.run(cmd, capture_output=True, text=True, env=env_vars)
        if result.returncode != 0:
            raise RuntimeError(f"lerobot-eval failed for {checkpoint}:\n{result.stderr[-4000:]}")
    info = json.loads(info_path.read_text())
    return {
        "success": {group: float(v["pc_success"]) for group, v in info["per_group"].items()},
        "overall": float(info["overall"]["pc_success"]),
        "eval_s": float(info["overall"].get("eval_s", 0.0)),
    }


def _mean_stderr(values: list[float]) -> tuple[float, float | None]:
    if len(values) == 1:
        return values[0], None
    return float(np.mean(values)), float(np.std(values, ddof=1) / np.sqrt(len(values)))


def _cell(mean: float, stderr: float | None) -> str:
    return f"{mean:.1f}" if stderr is None else f"{mean:.1f}({stderr:.1f})"


def machine_description() -> str:
    import torch

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "no GPU"
    return f"{cpu}, {os.cpu_count()} cores, {gpu}; Python {platform.python_version()}, torch {torch.__version__}"


def trivial_goal_fraction(env: str, tasks: list[str], n_episodes: int, seed: int = 100_000) -> dict[str, float]:
    """Share of evaluation goals already satisfied at the start (counted as successes by the paper's protocol)."""
    from eval_envs.goal_eval import GoalConditionedEnv

    out = {}
    for task in tasks:
        e = GoalConditionedEnv(env, task, render_mode=None)
        hits = 0
        for i in range(n_episodes):
            e.reset(seed=seed + i)
            hits += e.goal_satisfied_at_start
        out[task] = 100.0 * hits / n_episodes
    return out


def _action_losses(checkpoints: dict[str, list[tuple[Path, dict]]]) -> set[str]:
    """The `action_loss` field of every trained run's saved policy config."""
    return {json.loads((path / "config.json").read_text()).get("action_loss", "mae")  # older configs: the paper's
            for entries in checkpoints.values() for path, _ in entries}


def _describe_action_loss(losses: set[str]) -> str:
    text = {"mae": "absolute-error action loss (the paper's)",
            "mse": "squared-error action loss (the paper's absolute error makes setpoint policies crawl; "
                   "docs/decisions.md)"}
    return " / ".join(text.get(loss, f"{loss} action loss") for loss in sorted(losses)) or "action loss unknown"


def write_report(cfg: BenchmarkConfig, dataset: Path, results: dict[str, list[dict]], seconds: dict[str, list[float]],
                 total_seconds: float, action_losses: set[str]) -> Path:
    from dataset_builders.summary import summarize
    from lerobot_plato.reporting import plot_training_curves

    cfg.report_dir.mkdir(parents=True, exist_ok=True)
    tasks = list(next(iter(results.values()))[0]["success"])
    paper = PAPER.get(cfg.env, {})
    header = "| method | " + " | ".join(tasks) + " | average |"
    sep = "|---" * (len(tasks) + 2) + "|"
    ours, theirs = [header, sep], [header, sep]
    for name, evals in results.items():
        cells = []
        for task in tasks:
            cells.append(_cell(*_mean_stderr([e["success"][task] for e in evals])))
        averages = [np.mean([e["success"][t] for t in tasks]) for e in evals]
        cells.append(_cell(*_mean_stderr(averages)))
        label = LABELS.get(name, name)
        ours.append(f"| {label} (ours, {len(evals)} seed{'s' if len(evals) > 1 else ''}) | " + " | ".join(cells) + " |")
        if name in paper:
            row = paper[name]
            known = [row[t][0] for t in tasks if t in row]
            avg = f"{np.mean(known):.1f}" + ("" if len(known) == len(tasks) else " (of the paper's columns)")
            theirs.append(f"| {label} (paper) | " + " | ".join(_cell(*row[t]) if t in row else "—" for t in tasks)
                          + f" | {avg} |")
    summary = summarize(dataset)
    trivial = trivial_goal_fraction(cfg.env, tasks, cfg.eval_episodes)
    curves = plot_training_curves(
        {f"{r}_seed{s}": cfg.run_dir / "runs" / f"{r}_seed{s}" for r in results for s in cfg.seeds
         if (cfg.run_dir / "runs" / f"{r}_seed{s}" / "train_log.csv").exists()},
        cfg.report_dir / "training_curves.png",
    )
    wall = {name: f"{np.mean(v) / 60:.1f} min" for name, v in seconds.items()}
    lines = [
        f"# {cfg.env} results (`lerobot-plato benchmark --env {cfg.env}`)",
        "",
        "Success rates in %, mean(std-err) over training seeds, each seed evaluated by `lerobot-eval "
        f"--env.type=plato_{cfg.env} --env.task=all` on {cfg.eval_episodes} episodes per primitive (the paper's "
        "protocol: the scripted primitive makes the goal from a random start, the start is restored exactly, and the "
        "policy has the goal rollout's length + 50 steps; success = best score over steps >= 0.5).",
        "",
        "## Ours",
        "",
        *ours,
        "",
        f"## Paper (Belkhale et al. 2022, {PAPER_TABLES[cfg.env]}, scripted play)",
        "",
        *theirs,
        "",
        "## Setup",
        "",
        f"- dataset: {summary.episodes} episodes, {summary.frames} frames ({summary.hours:.1f} h at {summary.fps} fps), "
        f"{summary.interactions} interactions, contact fraction {summary.contact_fraction:.2f}",
        f"- training: fast trainer, {cfg.steps} steps x batch {cfg.batch_size} per run "
        f"({cfg.steps * cfg.batch_size / 1e6:.2f} M samples), Adam, the paper's Table 1 hyperparameters, "
        + _describe_action_loss(action_losses)
        + (f"; extra policy arguments: `{' '.join(cfg.policy_args)}`" if cfg.policy_args else ""),
        f"- wall time per training run: " + ", ".join(f"{LABELS.get(k, k)} {v}" for k, v in wall.items()),
        f"- total benchmark wall time: {total_seconds / 3600:.2f} h",
        f"- machine: {machine_description()}",
        "- goals already satisfied at the start (counted as successes for every method, as in the paper's protocol): "
        + ", ".join(f"{t} {v:.0f}%" for t, v in trivial.items()),
        "",
        f"![training curves]({curves.name})",
        "",
    ]
    report = cfg.report_dir / "README.md"
    report.write_text("\n".join(lines))
    (cfg.report_dir / "results.json").write_text(json.dumps({"results": results, "train_seconds": seconds}, indent=2))
    return report


def ship_best_checkpoints(cfg: BenchmarkConfig, checkpoints: dict[str, list[tuple[Path, dict]]]) -> None:
    """Copy each method's best seed to checkpoints_dir/<method>/ with its results in the model card."""
    from lerobot.configs import PreTrainedConfig

    from lerobot_plato.model_card import record_eval_results

    if cfg.checkpoints_dir is None:
        return
    for name, entries in checkpoints.items():
        if name not in METHODS:
            continue
        path, result = max(entries, key=lambda e: e[1]["overall"])
        target = cfg.checkpoints_dir / name
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(path, target, ignore=shutil.ignore_patterns("fast_train_config.json"))
        config = PreTrainedConfig.from_pretrained(target)
        protocol = (f"`lerobot-eval --env.type=plato_{cfg.env} --env.task=all`, {cfg.eval_episodes} episodes per "
                    f"primitive (best of {len(entries)} seeds; overall {result['overall']:.1f}%).")
        record_eval_results(target, config, result["success"], protocol,
                            dataset={"env": cfg.env, "source": "lerobot-plato benchmark scripted play"})


def run_benchmark(cfg: BenchmarkConfig) -> Path:
    from concurrent.futures import ThreadPoolExecutor, as_completed

    from tqdm import tqdm

    start = time.perf_counter()
    dataset = record_dataset(cfg)
    runs = plan_runs(cfg, dataset)

    def train_and_evaluate(run: Run) -> tuple[Run, Path, float, dict]:
        checkpoint, train_seconds = train_run(cfg, run)
        result = evaluate(checkpoint, cfg.env, cfg.eval_episodes, cfg.eval_batch_size, cfg.run_dir / "eval" / run.key)
        print(f"{run.key}: overall {result['overall']:.1f}% " + " ".join(
            f"{k}={v:.0f}" for k, v in result["success"].items()), flush=True)
        return run, checkpoint, train_seconds, result

    results: dict[str, list[dict]] = {}
    seconds: dict[str, list[float]] = {}
    checkpoints: dict[str, list[tuple[Path, dict]]] = {}
    with ThreadPoolExecutor(max_workers=cfg.jobs) as pool, tqdm(total=len(runs), desc="benchmark runs") as bar:
        futures = [pool.submit(train_and_evaluate, run) for run in runs]
        for future in as_completed(futures):
            future.result()
            bar.update(1)
    for future in futures:  # in plan order, so that seeds are listed in order
        run, checkpoint, train_seconds, result = future.result()
        results.setdefault(run.name, []).append(result)
        seconds.setdefault(run.name, []).append(train_seconds)
        checkpoints.setdefault(run.name, []).append((checkpoint, result))
    report = write_report(cfg, dataset, results, seconds, time.perf_counter() - start, _action_losses(checkpoints))
    ship_best_checkpoints(cfg, checkpoints)
    return report
