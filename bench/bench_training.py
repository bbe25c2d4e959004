"""Training throughput: the fast trainer vs stock `lerobot-train`, same model, data and machine, one run.

For each policy type, both trainers run a few steps on the same play dataset with the same batch size:

* stock `lerobot-train` (LeRobotDataset windows through its DataLoader, `--num_workers` 0 and 2): samples/s from
  its own log line (`smp/s`, averaged over the logged steps after warm-up);
* `lerobot-plato train` (in-memory table, §4.2 sampling): samples/s and the share of each step spent preparing
  data, from its train_log.csv.

    .venv/bin/python bench/bench_training.py --dataset data/block2d_play
"""

from __future__ import annotations

import argparse
import csv
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

BIN = Path(sys.executable).parent


def _env(threads: int) -> dict[str, str]:
    """Offline, and the same number of torch CPU threads for both trainers."""
    return {"HF_HUB_OFFLINE": "1", "PATH": str(BIN), "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads)}


def stock_samples_per_s(policy: str, dataset: Path, batch: int, steps: int, workers: int, out: Path,
                        threads: int) -> float:
    cmd = [str(BIN / "lerobot-train"), f"--policy.type={policy}", "--dataset.repo_id=local/bench",
           f"--dataset.root={dataset}", "--policy.device=cpu", "--policy.push_to_hub=false", f"--steps={steps}",
           f"--batch_size={batch}", f"--num_workers={workers}", f"--save_freq={steps}", "--log_freq=5",
           f"--output_dir={out}"]
    result = subprocess.run(cmd, capture_output=True, text=True, env=_env(threads))
    if result.returncode != 0:
        raise RuntimeError(result.stderr[-3000:])
    rates = [float(m) for m in re.findall(r"smp/s:([0-9.]+)", result.stdout + result.stderr)]
    if not rates:
        raise RuntimeError("no smp/s in lerobot-train's log")
    return sum(rates[1:]) / len(rates[1:]) if len(rates) > 1 else rates[0]


def fast_samples_per_s(policy: str, dataset: Path, batch: int, steps: int, out: Path,
                       threads: int) -> tuple[float, float]:
    cmd = [str(BIN / "lerobot-plato"), "train", "--policy", policy, "--dataset", str(dataset), "--output-dir",
           str(out), "--steps", str(steps), "--batch-size", str(batch), "--log-freq", str(steps // 4),
           "--save-freq", str(steps), "--device", "cpu", "--num-threads", str(threads)]
    result = subprocess.run(cmd, capture_output=True, text=True, env=_env(threads))
    if result.returncode != 0:
        raise RuntimeError(result.stderr[-3000:])
    rows = list(csv.DictReader((out / "train_log.csv").open()))[1:]  # first window includes warm-up
    sps = sum(float(r["samples_per_s"]) for r in rows) / len(rows)
    data = sum(float(r["data_fraction"]) for r in rows) / len(rows)
    return sps, data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", type=Path, required=True)
    parser.add_argument("--policies", default="plato,play_lmp,play_gcbc")
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--stock-steps", type=int, default=30)
    parser.add_argument("--fast-steps", type=int, default=200)
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads of both trainers")
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_training_"))
    print(f"batch {args.batch_size}; {args.threads} torch thread(s) per trainer; dataset {args.dataset}")
    print(f"{'policy':<11}{'stock w=0':>11}{'stock w=2':>11}{'fast':>10}{'fast/best stock':>17}{'fast data %':>13}")
    try:
        for policy in args.policies.split(","):
            stock = {w: stock_samples_per_s(policy, args.dataset, args.batch_size, args.stock_steps, w,
                                            tmp / f"{policy}_stock{w}", args.threads) for w in (0, 2)}
            fast, data = fast_samples_per_s(policy, args.dataset, args.batch_size, args.fast_steps, tmp / f"{policy}_fast",
                                            args.threads)
            best = max(stock.values())
            print(f"{policy:<11}{stock[0]:>11.0f}{stock[2]:>11.0f}{fast:>10.0f}{fast / best:>16.0f}x{data * 100:>12.1f}%",
                  flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
