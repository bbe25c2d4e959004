"""Model cards: every saved checkpoint gets a filled `README.md` (method, paper, dataset, hyperparameters, results).

The templates live in the top-level `model_cards/` package, one per method. `PlayPolicy._save_pretrained` calls
`write_model_card` (so both `lerobot-train` and the fast trainer write it); evaluation results, when known, are
stored next to the checkpoint as `eval_results.json` (per-primitive success rates) and rendered into the card.
"""

from __future__ import annotations

import dataclasses
import json
from importlib import resources
from pathlib import Path
from typing import Any

EVAL_RESULTS = "eval_results.json"
ENV_TYPES = {8: "plato_block2d"}  # object-state size -> LeRobot env type, for the usage line of 2D checkpoints

SKIPPED_FIELDS = {"input_features", "output_features", "normalization_mapping", "pretrained_path", "push_to_hub",
                  "repo_id", "private", "tags", "license", "device", "use_amp", "use_peft", "pretrained_revision"}


def _template(policy_type: str) -> str:
    return resources.files("model_cards").joinpath(f"{policy_type}.md").read_text()


def _hyperparameter_table(config: Any) -> str:
    rows = ["| field | value |", "|---|---|"]
    for f in dataclasses.fields(config):
        if f.name in SKIPPED_FIELDS or f.name.startswith("_"):
            continue
        rows.append(f"| `{f.name}` | `{getattr(config, f.name)}` |")
    features = ", ".join(f"`{k}` {tuple(v.shape)}" for k, v in config.input_features.items())
    rows.append(f"| inputs | {features} |")
    rows.append(f"| outputs | " + ", ".join(f"`{k}` {tuple(v.shape)}" for k, v in config.output_features.items()) + " |")
    return "\n".join(rows)


def _dataset_section(dataset: dict | None) -> str:
    if not dataset:
        return "Not recorded with this checkpoint."
    return "\n".join(f"- {k}: {v}" for k, v in dataset.items())


def _evaluation_section(results: dict | None) -> str:
    if not results:
        return "Not evaluated yet: run the `lerobot-eval` command above (or `lerobot-plato benchmark`)."
    lines = []
    if "protocol" in results:
        lines.append(results["protocol"] + "\n")
    per_primitive = results.get("success", {})
    lines += ["| primitive | success (%) |", "|---|---|"]
    lines += [f"| {name} | {value:.1f} |" for name, value in per_primitive.items()]
    return "\n".join(lines)


def write_model_card(directory: Path | str, config: Any, dataset: dict | None = None) -> Path:
    """Fill the method's template into `<directory>/README.md` (reads `eval_results.json` there if present)."""
    directory = Path(directory)
    results_path = directory / EVAL_RESULTS
    results = json.loads(results_path.read_text()) if results_path.exists() else None
    object_dim = config.input_features["observation.environment_state"].shape[0]
    env_type = ENV_TYPES.get(object_dim, "plato_<env>")
    text = _template(config.type).format(
        env=(dataset or {}).get("env", env_type.removeprefix("plato_")),
        path=str(directory),
        env_type=env_type,
        dataset=_dataset_section(dataset),
        hyperparameters=_hyperparameter_table(config),
        evaluation=_evaluation_section(results),
    )
    path = directory / "README.md"
    path.write_text(text)
    return path


def record_eval_results(directory: Path | str, config: Any, success: dict[str, float], protocol: str,
                        dataset: dict | None = None) -> Path:
    """Store per-primitive success rates next to a checkpoint and refresh its model card."""
    directory = Path(directory)
    (directory / EVAL_RESULTS).write_text(json.dumps({"protocol": protocol, "success": success}, indent=2))
    return write_model_card(directory, config, dataset)
