"""PLATO, Play-LMP and Play-GCBC as LeRobot policies: learning, KL, replanning, save/load, LeRobot factories."""

import json
import subprocess
import sys

import numpy as np
import pytest
import torch
from lerobot.configs import FeatureType
from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
from lerobot.policies.factory import get_policy_class, make_policy, make_pre_post_processors

from lerobot_plato.policies import PlatoConfig, PlatoPolicy, PlayGcbcConfig, PlayLmpConfig
from lerobot_plato.train import FrameTable, TrainConfig, load_train_log, make_policy_config, train
from lerobot_plato.data import load_play_table

POLICIES = ("plato", "play_lmp", "play_gcbc")
GOAL = "observation.goal"


def build(policy_type, dataset, **overrides):
    meta = LeRobotDatasetMetadata("local/synthetic", root=dataset)
    cfg = make_policy_config(policy_type, [f"--policy.{k}={v}" for k, v in overrides.items()], "cpu")
    policy = make_policy(cfg, ds_meta=meta)
    pre, post = make_pre_post_processors(cfg, dataset_stats=meta.stats)
    return policy, pre, post, meta


@pytest.fixture(scope="module")
def trained(synthetic_dataset, tmp_path_factory):
    """Each policy trained briefly with the fast trainer (module-scoped: shared by several tests)."""
    runs = {}
    for policy_type in POLICIES:
        out = tmp_path_factory.mktemp(policy_type)
        cfg = TrainConfig(policy=policy_type, dataset=synthetic_dataset, output_dir=out, steps=160, batch_size=32,
                          log_freq=20, save_freq=160, seed=0, policy_args=["--policy.optimizer_lr=2e-3"])
        runs[policy_type] = (train(cfg, show_progress=False), out)
    return runs


@pytest.mark.parametrize("policy_type", POLICIES)
def test_each_policy_fits_a_tiny_dataset(trained, policy_type):
    log = load_train_log(trained[policy_type][1])
    assert log["action_loss"][-1] < 0.35 * log["action_loss"][0], log["action_loss"]
    if policy_type != "play_gcbc":
        assert np.isfinite(log["kl"]).all() and (log["kl"] >= 0).all()


@pytest.mark.parametrize("policy_type", ("plato", "play_lmp"))
def test_kl_term_is_finite_and_beta_scaled(synthetic_dataset, policy_type):
    policy, pre, _, _ = build(policy_type, synthetic_dataset)
    frames = FrameTable(load_play_table(synthetic_dataset), policy, pre, torch.device("cpu"))
    torch.manual_seed(0)
    sample = frames.sample(32)
    losses = {}
    for beta in (0.0, 0.5):
        policy.config.beta = beta
        torch.manual_seed(1)  # the same posterior sample z for both
        losses[beta], logs = policy(sample)
    assert np.isfinite(logs["kl"]) and logs["kl"] > 0
    assert (losses[0.5] - losses[0.0]).item() == pytest.approx(0.5 * logs["kl"], rel=1e-4)


@pytest.mark.parametrize("policy_type", POLICIES)
def test_select_action_plans_once_per_replan_horizon_and_holds_the_plan(synthetic_dataset, policy_type):
    policy, _, _, _ = build(policy_type, synthetic_dataset, replan_horizon=7)
    policy.eval()
    calls = []
    original_plan = policy.model.plan
    policy.model.plan = lambda *a: calls.append(policy._steps) or original_plan(*a)
    batch = {
        "observation.state": torch.randn(3, 5),
        "observation.environment_state": torch.randn(3, 8),
        GOAL: torch.randn(3, 8),
    }
    held = []
    for step in range(20):
        hidden_before = policy._hidden
        action = policy.select_action({k: v + 0.01 * step for k, v in batch.items()})
        assert action.shape == (3, 3)
        if step % 7 == 0:
            assert hidden_before is None or step == 0 or policy._hidden is not None
        held.append(policy._plan)
    assert calls == [0, 7, 14]  # the prior is queried once every T steps
    if policy_type != "play_gcbc":
        for step in range(20):
            assert held[step] is held[step - step % 7]  # the same plan object between replans
        assert not torch.equal(held[0], held[7])
    policy.reset()
    assert policy._plan is None and policy._hidden is None and policy._steps == 0


def test_gru_state_is_reset_when_replanning(synthetic_dataset):
    """Replanning restarts the GRU: the action after T steps equals a fresh policy's first action with that plan."""
    policy, _, _, _ = build("plato", synthetic_dataset, replan_horizon=5)
    policy.eval()
    obs = [{"observation.state": torch.randn(1, 5), "observation.environment_state": torch.randn(1, 8),
            GOAL: torch.randn(1, 8)} for _ in range(6)]
    actions = [policy.select_action(o) for o in obs]
    policy.reset()
    assert torch.allclose(policy.select_action(obs[5]), actions[5])


@pytest.mark.parametrize("policy_type", POLICIES)
def test_save_and_from_pretrained_give_identical_actions(trained, policy_type):
    path = trained[policy_type][0]
    cls = get_policy_class(policy_type)
    a, b = cls.from_pretrained(path), cls.from_pretrained(path)
    pre, post = make_pre_post_processors(a.config, pretrained_path=str(path))
    g = torch.Generator().manual_seed(0)
    for _ in range(25):
        raw = {"observation.state": torch.randn(2, 5, generator=g),
               "observation.environment_state": torch.randn(2, 8, generator=g), GOAL: torch.randn(2, 8, generator=g)}
        out_a = post(a.select_action(pre(raw)))
        out_b = post(b.select_action(pre(raw)))
        assert torch.equal(out_a, out_b)
    assert (path / "config.json").exists() and (path / "model.safetensors").exists()


def test_plato_from_pretrained_is_a_plato_policy(trained):
    policy = PlatoPolicy.from_pretrained(trained["plato"][0])
    assert isinstance(policy, PlatoPolicy) and policy.config.latent_dim == 16


@pytest.mark.parametrize("policy_type", POLICIES)
def test_lerobot_factories_build_each_type_from_dataset_metadata(synthetic_dataset, policy_type):
    policy, pre, post, meta = build(policy_type, synthetic_dataset)
    assert type(policy).name == policy_type
    features = policy.config.input_features
    assert "observation.contact" not in features, "the contact label must never be a network input"
    assert features[GOAL].type is FeatureType.ENV and features[GOAL].shape == (8,)
    # the goal is normalised with the object-state statistics
    env = torch.tensor(meta.stats["observation.environment_state"]["mean"], dtype=torch.float32)[None]
    out = pre({"observation.state": torch.zeros(1, 5), "observation.environment_state": env, GOAL: env.clone()})
    assert torch.allclose(out[GOAL], torch.zeros(1, 8), atol=1e-5)
    assert torch.allclose(out["observation.environment_state"], out[GOAL])


STOCK_TRAIN = """
import sys
from lerobot.scripts.lerobot_train import main
for argv in {runs!r}:
    sys.argv = ["lerobot-train", *argv]
    main()
"""


def test_stock_lerobot_train_runs_ten_steps_for_each_type(synthetic_dataset, tmp_path):
    """Ten steps of LeRobot's own lerobot-train per policy type (one interpreter, three runs, to save imports)."""
    runs = [[f"--policy.type={t}", "--dataset.repo_id=local/synthetic", f"--dataset.root={synthetic_dataset}",
             "--policy.device=cpu", "--policy.push_to_hub=false", "--steps=10", "--batch_size=4",
             "--num_workers=0", "--save_freq=10", "--log_freq=5", f"--output_dir={tmp_path / t}"] for t in POLICIES]
    result = subprocess.run([sys.executable, "-c", STOCK_TRAIN.format(runs=runs)], capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert (result.stdout + result.stderr).count("loss:") >= 6  # two log lines per run
    for policy_type in POLICIES:
        ckpt = tmp_path / policy_type / "checkpoints" / "000010" / "pretrained_model"
        assert json.loads((ckpt / "config.json").read_text())["type"] == policy_type
        policy = get_policy_class(policy_type).from_pretrained(ckpt)
        assert policy.config.input_features[GOAL].shape == (8,)


def test_bad_configs_fail_at_start_naming_the_field(synthetic_dataset, tmp_path):
    with pytest.raises(ValueError, match="replan_horizon.*horizon"):
        PlatoConfig(horizon=10, replan_horizon=20)
    with pytest.raises(ValueError, match="window_lookahead"):
        PlatoConfig(window_lookahead=5)
    with pytest.raises(ValueError, match="action_loss must be 'mse' or 'mae'"):
        PlayGcbcConfig(action_loss="huber")
    with pytest.raises(ValueError, match="posterior_readout"):
        PlayLmpConfig(posterior_readout="middle")
    cfg = PlayGcbcConfig()
    from lerobot.configs import PolicyFeature

    cfg.input_features = {
        "observation.state": PolicyFeature(FeatureType.STATE, (5,)),
        "observation.environment_state": PolicyFeature(FeatureType.ENV, (8,)),
        "observation.image": PolicyFeature(FeatureType.VISUAL, (3, 64, 64)),
    }
    cfg.output_features = {"action": PolicyFeature(FeatureType.ACTION, (3,))}
    with pytest.raises(ValueError, match=r"does not know the input feature\(s\) \['observation.image'\]"):
        cfg.validate_features()
    with pytest.raises(ValueError, match="--policy must be one of"):
        TrainConfig(policy="act", dataset=synthetic_dataset, output_dir=tmp_path)
    with pytest.raises(ValueError, match="--policy.<field>"):
        TrainConfig(policy="plato", dataset=synthetic_dataset, output_dir=tmp_path, policy_args=["--horizon=3"])


def test_plato_refuses_a_dataset_without_contact():
    with pytest.raises(ValueError, match="PLATO segments play.*observation.contact"):
        PlatoConfig().set_dataset_feature_metadata({"observation.state": {}, "action": {}})


def test_plato_variants_change_the_networks(synthetic_dataset):
    base, *_ = build("plato", synthetic_dataset)
    pre_variant, *_ = build("plato", synthetic_dataset, posterior_includes_pre_interaction="true")
    r_variant, *_ = build("plato", synthetic_dataset, prior_includes_proprio="true")
    assert base.model.prior[0].in_features == 16 and r_variant.model.prior[0].in_features == 21
    frames = FrameTable(load_play_table(synthetic_dataset), pre_variant, make_pre_post_processors(
        pre_variant.config, dataset_stats=LeRobotDatasetMetadata("local/s", root=synthetic_dataset).stats)[0],
        torch.device("cpu"))
    loss, _ = pre_variant(frames.sample(8))
    assert torch.isfinite(loss)


def test_fast_trainer_resumes_from_its_last_checkpoint(synthetic_dataset, tmp_path):
    out = tmp_path / "run"
    common = dict(policy="play_gcbc", dataset=synthetic_dataset, output_dir=out, batch_size=16, log_freq=5,
                  save_freq=10, seed=3)
    train(TrainConfig(steps=10, **common), show_progress=False)
    with pytest.raises(FileExistsError, match="--resume"):
        train(TrainConfig(steps=20, **common), show_progress=False)
    last = train(TrainConfig(steps=20, resume=True, **common), show_progress=False)
    assert last.resolve().parent.name == "000020"
    log = load_train_log(out)
    assert log["step"].tolist() == [5, 10, 15, 20]
    assert json.loads((last / "fast_train_config.json").read_text())["step"] == 20
    step = json.loads((out / "checkpoints" / "000020" / "training_state" / "training_step.json").read_text())
    assert step["step"] == 20
    with pytest.raises(FileNotFoundError, match="--resume"):
        train(TrainConfig(steps=5, resume=True, **{**common, "output_dir": tmp_path / "none"}), show_progress=False)


@pytest.mark.parametrize("policy_type", POLICIES)
def test_the_action_decoder_does_not_see_the_robot_velocity_by_default(synthetic_dataset, policy_type):
    policy, *_ = build(policy_type, synthetic_dataset)
    assert policy.config.proprio_velocity_indices == [2, 3]  # from the names x, y, vx, vy, grab
    assert policy.config.policy_proprio_indices == [0, 1, 4]
    policy.eval()
    batch = {"observation.state": torch.randn(2, 5), "observation.environment_state": torch.randn(2, 8),
             GOAL: torch.randn(2, 8)}
    a = policy.select_action(batch)
    policy.reset()
    moved = {**batch, "observation.state": batch["observation.state"].clone()}
    moved["observation.state"][:, 2:4] += 5.0
    b = policy.select_action(moved)
    if policy_type == "play_lmp":  # Play-LMP's prior sees the whole robot state (as in the paper)
        assert not torch.allclose(a, b)
    else:
        assert torch.allclose(a, b)
    seeing, *_ = build(policy_type, synthetic_dataset, policy_sees_velocity="true")
    assert seeing.config.policy_proprio_indices == [0, 1, 2, 3, 4]


def test_a_policy_without_memory_acts_on_the_current_step_only():
    from lerobot_plato.policies.common.networks import RecurrentPolicy

    torch.manual_seed(0)
    inputs = torch.randn(3, 6, 4)
    changed = inputs.clone()
    changed[:, :5] += 1.0  # every step but the last
    for memory in (True, False):
        policy = RecurrentPolicy(4, 16, 2, head_hidden_layers=1, memory=memory)
        a, hidden = policy(inputs)
        b, _ = policy(changed)
        assert torch.allclose(a[:, -1], b[:, -1]) == (not memory)
        assert (hidden is None) == (not memory)
        steps = torch.cat([policy(inputs[:, t:t + 1])[0] for t in range(6)], dim=1)  # one step at a time, no state
        assert torch.allclose(steps, a, atol=1e-6) == (not memory)


def test_the_action_loss_is_squared_or_absolute_error_over_valid_steps():
    from lerobot_plato.policies.common.networks import masked_action_error

    prediction, target = torch.zeros(1, 3, 2), torch.tensor([[[2.0, 2.0], [1.0, 1.0], [9.0, 9.0]]])
    valid = torch.tensor([[True, True, False]])  # the padded last step is ignored
    assert masked_action_error(prediction, target, valid).item() == pytest.approx(2.5)
    assert masked_action_error(prediction, target, valid, squared=False).item() == pytest.approx(1.5)
