"""The network blocks and losses shared by PLATO, Play-LMP and Play-GCBC (written once, used by all three).

Architectures follow §5 of the reference description of the authors' code (`model_architectures.py`):

* `mlp`: Linear/ReLU stack;
* `gaussian`: a diagonal Gaussian from an MLP output of size 2*z (mean, softplus std clamped to [1e-6, 1e6]);
* `SequenceEncoder`: the posterior's 2-layer bidirectional GRU and its readout;
* `RecurrentPolicy`: a 2-layer unidirectional GRU over per-step inputs followed by an MLP head, usable over a whole
  window (training) or one step at a time with a carried hidden state (`select_action`);
* `masked_action_error`: the action loss (squared or absolute error) over the valid (non-padded) steps, per sample;
* `kl_divergence`: KL(posterior || prior), summed over latent dimensions, per sample;
* `weighted_mean`: the batch reduction with optional per-sample weights.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.distributions import Normal

MIN_STD, MAX_STD = 1e-6, 1e6


def mlp(in_dim: int, hidden: list[int], out_dim: int) -> nn.Sequential:
    """Linear -> ReLU for each hidden width, then a final Linear."""
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), nn.ReLU()]
        in_dim = width
    layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


def gaussian(params: Tensor) -> Normal:
    """Diagonal Gaussian from (..., 2*z) parameters: mean and softplus standard deviation."""
    mean, raw_std = params.chunk(2, dim=-1)
    return Normal(mean, F.softplus(raw_std).clamp(MIN_STD, MAX_STD))


class SequenceEncoder(nn.Module):
    """Posterior encoder q(z | window): 2-layer bidirectional GRU -> MLP(2h -> 2h -> 2z) -> Gaussian.

    readout "both_ends" (default): the forward direction's output at the last step concatenated with the backward
    direction's output at the first step, so both halves have seen the whole window. "last_step" reproduces the
    authors' code (surprise S5): both directions read at the last step, where the backward half has only seen the
    final frame.
    """

    def __init__(self, in_dim: int, hidden: int, latent_dim: int, num_layers: int = 2, readout: str = "both_ends"):
        super().__init__()
        if readout not in ("both_ends", "last_step"):
            raise ValueError(f"posterior readout must be 'both_ends' or 'last_step', got {readout!r}")
        self.readout = readout
        self.hidden = hidden
        self.gru = nn.GRU(in_dim, hidden, num_layers=num_layers, batch_first=True, bidirectional=True)
        self.head = mlp(2 * hidden, [2 * hidden], 2 * latent_dim)

    def forward(self, sequence: Tensor) -> Normal:
        out, _ = self.gru(sequence)  # (B, T, 2h): [forward | backward]
        if self.readout == "both_ends":
            summary = torch.cat([out[:, -1, : self.hidden], out[:, 0, self.hidden :]], dim=-1)
        else:
            summary = out[:, -1]
        return gaussian(self.head(summary))


class RecurrentPolicy(nn.Module):
    """pi(a_t | inputs_t): 2-layer GRU over per-step inputs, then an MLP head to the action.

    With `memory=False` every step is its own length-1 sequence from a zero hidden state (the same GRU cells, no
    state carried between steps), so the action depends on the current inputs only.
    """

    def __init__(self, in_dim: int, hidden: int, action_dim: int, head_hidden_layers: int, num_layers: int = 2,
                 memory: bool = True):
        super().__init__()
        self.memory = memory
        self.gru = nn.GRU(in_dim, hidden, num_layers=num_layers, batch_first=True)
        self.head = mlp(hidden, [hidden] * head_hidden_layers, action_dim)

    def forward(self, inputs: Tensor, hidden: Tensor | None = None) -> tuple[Tensor, Tensor | None]:
        """inputs (B, T, D) -> actions (B, T, A) and the final hidden state (num_layers, B, h), None without memory."""
        if not self.memory:
            batch, steps, dim = inputs.shape
            out, _ = self.gru(inputs.reshape(batch * steps, 1, dim))
            return self.head(out).reshape(batch, steps, -1), None
        out, hidden = self.gru(inputs, hidden)
        return self.head(out), hidden


def add_object_noise(objects: Tensor, std: float, training: bool) -> Tensor:
    """The sim-to-real augmentation: Gaussian noise on the normalised object state (training only)."""
    return objects + std * torch.randn_like(objects) if training and std > 0 else objects


class ProprioSelect(nn.Module):
    """The robot-state dimensions the action decoder sees (all but the velocities, by default)."""

    def __init__(self, keep: list[int], total: int):
        super().__init__()
        self.all = len(keep) == total
        self.register_buffer("keep", torch.tensor(keep, dtype=torch.long), persistent=False)

    def forward(self, proprio: Tensor) -> Tensor:
        return proprio if self.all else proprio.index_select(-1, self.keep)


def masked_action_error(prediction: Tensor, target: Tensor, valid: Tensor | None = None,
                        squared: bool = True) -> Tensor:
    """Per-sample mean squared (or absolute) error over valid steps: (B, T, A), (B, T, A), (B, T) bool -> (B,)."""
    diff = prediction - target
    err = (diff.square() if squared else diff.abs()).mean(dim=-1)  # (B, T)
    if valid is None:
        return err.mean(dim=-1)
    valid = valid.to(err.dtype)
    return (err * valid).sum(dim=-1) / valid.sum(dim=-1).clamp_min(1.0)


def kl_divergence(posterior: Normal, prior: Normal) -> Tensor:
    """KL(posterior || prior) summed over latent dimensions: (B,). Both sides get gradients (no detach)."""
    return torch.distributions.kl_divergence(posterior, prior).sum(dim=-1)


def weighted_mean(values: Tensor, weight: Tensor | None) -> Tensor:
    """Batch mean of per-sample values, optionally importance-weighted (weights need not sum to 1)."""
    if weight is None:
        return values.mean()
    return (values * weight).sum() / weight.sum().clamp_min(torch.finfo(values.dtype).tiny)
