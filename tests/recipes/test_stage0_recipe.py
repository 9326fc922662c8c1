"""Stage 0 (imitation of the oracle) as a user runs it, and what it learns on a tiny world."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from ksaven import keys
from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict, load_config
from ksaven.train.imitation import ImitationConfig, TeacherMix, check_imitation, optimal_set_loss
from ksaven.train.stage0 import Stage0Config
from ksaven.train.stage1 import Stage1Config, run_stage1
from ksaven.world.navigation import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
TINY = [
    "num_envs=2",
    "num_houses=6",
    "max_steps=12",
    "model.d_model=16",
    "model.location_width=4",
    "imitation.frames_per_batch=24",
    "imitation.batch_size=16",
    "imitation.logger=''",
]


def recipe(*args, cwd):
    return subprocess.run(
        [sys.executable, str(RECIPES / "stage0.py"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=os.environ.copy(),
        timeout=600,
    )


def test_the_yaml_is_the_dataclass_defaults_and_bad_settings_are_named(tmp_path):
    assert config_dict(load_config(Stage0Config, "stage0")) == config_dict(Stage0Config())
    with pytest.raises(ValueError, match=r"imitation.teacher=\[1.5\]"):
        check_imitation(ImitationConfig(teacher=[1.5]))
    with pytest.raises(ValueError, match="less than one batch"):
        check_imitation(ImitationConfig(total_frames=1000, frames_per_batch=1600))
    run = recipe(f"out_dir={tmp_path}/a", cwd=tmp_path)
    assert run.returncode == 2 and "pretrain_audio.py" in run.stderr and "Traceback" not in run.stderr


def test_the_teacher_mix_takes_the_oracles_action_at_its_rate():
    torch.manual_seed(0)
    student, teacher = torch.zeros(20_000, dtype=torch.long), torch.ones(20_000, dtype=torch.long)
    for p in (0.0, 0.25, 1.0):
        action, acted = TeacherMix(p)(student, teacher)
        assert torch.equal(action, acted.long()) and abs(acted.float().mean().item() - p) < 0.02


def test_overrule_stop_replaces_only_a_stop_the_teacher_would_not_call():
    student = torch.tensor([STOP, STOP, MOVE_FORWARD, TURN_LEFT])
    teacher = torch.tensor([STOP, TURN_RIGHT, TURN_LEFT, STOP])
    action, acted = TeacherMix(0.0, overrule_stop=True)(student, teacher)
    assert action.tolist() == [STOP, TURN_RIGHT, MOVE_FORWARD, TURN_LEFT]
    assert acted.tolist() == [False, True, False, False]
    assert torch.equal(TeacherMix(0.0)(student, teacher)[0], student)


def test_a_collection_temperature_sharpens_the_students_own_draws():
    torch.manual_seed(0)
    logits = torch.log(torch.tensor([0.2, 0.2, 0.4, 0.2])).expand(10_000, 4)
    student, teacher = torch.zeros(10_000, dtype=torch.long), torch.full((10_000,), STOP)
    cold, _ = TeacherMix(0.0, temperature=0.1)(student, teacher, logits)
    assert (cold == TURN_LEFT).float().mean() > 0.99
    warm, _ = TeacherMix(0.0, temperature=1.0)(student, teacher, logits)
    assert torch.equal(warm, student)  # at 1 the actor's own draw is kept
    with pytest.raises(ValueError, match="imitation.temperature=0"):
        check_imitation(ImitationConfig(temperature=0))


def test_the_optimal_set_loss_credits_every_optimal_action():
    logits = torch.tensor([[0.0, 1.0, 1.0, -1.0], [2.0, 0.0, 0.0, 0.0]])
    one = torch.tensor([[False, True, False, False], [True, False, False, False]])
    both = torch.tensor([[False, True, True, False], [True, False, False, False]])
    ce = torch.nn.functional.cross_entropy(logits, torch.tensor([MOVE_FORWARD, STOP]))
    torch.testing.assert_close(optimal_set_loss(logits, one), ce)  # one optimal action: the cross-entropy
    assert optimal_set_loss(logits, both) < ce
    # the gradient no longer pushes one tied action down for the other
    x = logits.clone().requires_grad_(True)
    optimal_set_loss(x, both).backward()
    assert x.grad[0, 1] == x.grad[0, 2] < 0
    with pytest.raises(ValueError, match="imitation.labels='best'"):
        check_imitation(ImitationConfig(labels="best"))


def test_a_tiny_stage0_run_with_the_facing_teacher_and_optimal_labels(tmp_path, fake_checkpoints):
    audio, vision = fake_checkpoints
    run = recipe(
        f"out_dir={tmp_path}/s0",
        f"audio_checkpoint={audio}",
        f"vision_checkpoint={vision}",
        *TINY,
        "variant=savi",
        "imitation.total_frames=48",
        "imitation.teacher=[1.0,0.0]",
        "imitation.epochs=1",
        "imitation.teacher_faces_goal=true",
        "imitation.labels=optimal",
        "--quiet",
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    assert "'train/accuracy_optimal': " in run.stdout
    saved = load_config(Stage0Config, tmp_path / "s0" / "config.yaml").imitation
    assert (saved.teacher_faces_goal, saved.labels) == (True, "optimal")


def test_a_tiny_stage0_run_imitates_and_stage1_starts_from_it(tmp_path, fake_checkpoints):
    audio, vision = fake_checkpoints
    checkpoints = [f"audio_checkpoint={audio}", f"vision_checkpoint={vision}"]
    run = recipe(
        f"out_dir={tmp_path}/s0",
        *checkpoints,
        *TINY,
        "imitation.total_frames=96",
        "imitation.teacher=[1.0,1.0]",
        "imitation.epochs=20",
        "--quiet",
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    state = load_checkpoint(tmp_path / "s0" / "last.pt", "ppo")
    assert (state["stage"], state["frames"], state["rounds"]) == (0, 96, 2)
    assert load_config(Stage0Config, tmp_path / "s0" / "config.yaml").imitation.total_frames == 96
    assert "'rounds': 2" in run.stdout and "'train/buffer_frames': 96.0" in run.stdout  # both rounds' frames
    # the teacher's most common action is about half of its labels; after 20 passes the student matches more
    accuracy = float(run.stdout.split("'train/accuracy': ")[1].split(",")[0])
    assert accuracy > 0.6, run.stdout
    # stage 1 starts from its weights; a checkpoint of another stage or model is refused
    stage1 = [
        *checkpoints,
        "num_envs=2",
        "num_houses=6",
        "max_steps=12",
        "model.d_model=16",
        "model.location_width=4",
        "ppo.total_frames=16",
        "ppo.frames_per_batch=16",
        "ppo.logger=''",
        "ppo.eval_every=0",
        f"init_checkpoint={tmp_path}/s0/last.pt",
        "ppo.lr=0.0",
        "ppo.location_lr=0.0",
    ]
    run_stage1(load_config(Stage1Config, "stage1", [f"out_dir={tmp_path}/s1", *stage1]), progress=False)
    after = load_checkpoint(tmp_path / "s1" / "last.pt", "ppo")["model"]
    for name in ("actor.weight", "entry.vision.net.cnn.0.weight", "locator.net.fc.weight"):
        if name in state["model"]:
            torch.testing.assert_close(after[name], state["model"][name])
    wrong = load_config(Stage1Config, overrides=[f"init_checkpoint={tmp_path}/s1/last.pt", "variant=ksaven"])
    with pytest.raises(ValueError, match="starts from a stage-0 run"):
        run_stage1(wrong, progress=False)
    # the weights are loaded over the GENs' initialisation, so a stage 1 of the other init starts from it too
    other_init = load_config(Stage1Config, "stage1", [f"out_dir={tmp_path}/s1b", *stage1, "model.gen_init=glorot"])
    run_stage1(other_init, progress=False)
    loaded = load_checkpoint(tmp_path / "s1b" / "last.pt", "ppo")["model"]
    torch.testing.assert_close(loaded["entry.gen_v.score"], state["model"]["entry.gen_v.score"])
    other = load_config(Stage1Config, overrides=[f"init_checkpoint={tmp_path}/s0/last.pt", "model.d_model=32"])
    with pytest.raises(ValueError, match="use the stage-0 run's model settings"):
        run_stage1(other, progress=False)


def test_the_student_never_reads_the_teacher(fake_checkpoints):
    from ksaven.train.policy import build_network, input_keys

    net = build_network("ksaven", d_model=16, heads=4, location_width=4)
    assert not set(input_keys(net)) & set(keys.PRIVILEGED)


def test_the_value_loss_trains_the_critic_head_and_nothing_else(tmp_path, fake_checkpoints):
    """The critic head reads the state detached: with or without the value loss, every other weight ends the same."""
    import functools

    from ksaven.train.env import make_agent_env
    from ksaven.train.imitation import train_imitation
    from ksaven.train.policy import build_network
    from ksaven.world import World

    audio, vision = fake_checkpoints
    make_env = functools.partial(
        make_agent_env,
        2,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        world=World(num_houses=6),
        max_steps=12,
        oracle=True,
    )
    weights = {}
    for coef in (0.0, 0.5):
        torch.manual_seed(0)
        net = build_network("ksaven", d_model=16, heads=4, location_width=4)
        config = ImitationConfig(
            total_frames=48,
            frames_per_batch=24,
            teacher=[1.0, 0.0],
            epochs=2,
            batch_size=16,
            value_coef=coef,
            logger="",
        )
        summary = train_imitation(net, make_env, config, tmp_path / str(coef), progress=False)
        weights[coef] = net.state_dict()
        assert summary["rounds"] == 2 and net.critic._forward_pre_hooks == {}  # the detaching hook is removed
    assert summary["grad/critic"] > 0
    for name, value in weights[0.0].items():
        if name.startswith("critic."):
            assert not torch.equal(value, weights[0.5][name]), name
        else:
            torch.testing.assert_close(value, weights[0.5][name], rtol=0, atol=0, msg=name)
