"""Plots for the reports: training curves, and a 2-D t-SNE of posterior latents coloured by primitive (Figure 8)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import torch

from lerobot_plato.train import load_train_log


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_training_curves(runs: dict[str, Path], out: Path) -> Path:
    """Action loss (and KL where logged) against the step, one line per run."""
    plt = _pyplot()
    logs = {name: load_train_log(path) for name, path in runs.items()}
    has_kl = any("kl" in log for log in logs.values())
    fig, axes = plt.subplots(1, 2 if has_kl else 1, figsize=(11 if has_kl else 6, 4), squeeze=False)
    for name, log in logs.items():
        if not log:
            continue
        axes[0, 0].plot(log["step"], log["action_loss"], label=name)
        if has_kl and "kl" in log:
            axes[0, 1].plot(log["step"], log["kl"], label=name)
    axes[0, 0].set(xlabel="step", ylabel="action loss (normalised, interaction / window)", yscale="log")
    if has_kl:
        axes[0, 1].set(xlabel="step", ylabel="KL(posterior || prior)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


@torch.no_grad()
def posterior_latents(checkpoint: Path, dataset: Path, n: int = 1500, seed: int = 0) -> tuple[np.ndarray, list[str]]:
    """Posterior means of `n` training samples (PLATO: interactions, Play-LMP: windows) and their primitive names.

    An interaction is labelled with the primitive acting in the middle of its contact period; a Play-LMP window with
    the primitive acting in most of its frames.
    """
    from lerobot.configs import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    from lerobot_plato.data import load_play_table
    from lerobot_plato.policies.common.policy import trajectory
    from lerobot_plato.train import FrameTable

    config = PreTrainedConfig.from_pretrained(checkpoint)
    config.device = "cpu"
    policy = get_policy_class(config.type).from_pretrained(checkpoint, config=config)
    preprocessor, _ = make_pre_post_processors(config, pretrained_path=str(checkpoint))
    table = load_play_table(dataset)
    if table.primitive is None:
        raise ValueError(f"{dataset}: no `primitive` column to colour the latents by")
    frames = FrameTable(table, policy, preprocessor, torch.device("cpu"))
    torch.manual_seed(seed)
    if config.type == "plato":
        windows = frames.sampler.sample(n, config.horizon, config.soft_boundary)
        bounds = frames.sampler.bounds[windows.interaction_id].numpy()
        labels = [table.primitive[(b[1] + b[2]) // 2] for b in bounds]
        latents = policy.model.encode(trajectory(frames.frames, windows.interaction.index, windows.interaction.is_pad))
    else:
        windows = frames.sampler.sample(n)
        labels = [Counter(table.primitive[row].tolist()).most_common(1)[0][0] for row in windows.index.numpy()]
        latents = policy.model.encode(trajectory(frames.frames, windows.index, windows.is_pad))
    return latents.mean.numpy(), labels


def plot_latent_tsne(checkpoints: dict[str, Path], dataset: Path, out: Path, n: int = 1500) -> Path:
    """Side-by-side 2-D t-SNE of each checkpoint's posterior latents, coloured by primitive (the paper's Figure 8)."""
    from sklearn.manifold import TSNE

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(checkpoints), figsize=(6 * len(checkpoints), 5.5), squeeze=False)
    colours = {}
    for ax, (title, checkpoint) in zip(axes[0], checkpoints.items(), strict=True):
        latents, labels = posterior_latents(checkpoint, dataset, n)
        xy = TSNE(n_components=2, init="pca", perplexity=30, random_state=0).fit_transform(latents)
        for label in sorted(set(labels)):
            colour = colours.setdefault(label, plt.cm.tab10(len(colours) % 10))
            mask = np.array([lab == label for lab in labels])
            ax.scatter(xy[mask, 0], xy[mask, 1], s=6, color=colour, label=label, alpha=0.7)
        ax.set_title(f"{title}: posterior latents (t-SNE)")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.legend(markerscale=3, fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
