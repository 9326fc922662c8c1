"""``ksaven quickstart``: the whole pipeline at a tiny scale, and what a second run reuses."""

from __future__ import annotations

import pytest

from ksaven import cli
from ksaven.quickstart import QuickstartConfig, run_quickstart, step_configs

TINY = dict(
    num_houses=6,
    num_episodes=3,
    sh_hs_episodes=4,
    audio_spectrograms=48,
    audio_epochs=1,
    vision_epochs=1,
    stage0_frames=96,
    stage1_frames=48,
    stage2_frames=24,
    num_envs=4,
    frames_per_batch=24,
    eval_envs=3,
)


def test_the_whole_pipeline_runs_and_a_second_run_reuses_every_step(tmp_path, capsys):
    from ksaven.checkpoints import load_checkpoint
    from ksaven.evaluate.figures import read_evaluation

    config = QuickstartConfig(out_dir=str(tmp_path / "qs"), **TINY)
    out = run_quickstart(config, progress=False)
    rows = list(out["table"])
    assert rows == ["random", "oracle", "savi (stage 2, temperature 0.5)", "ksaven (stage 2, temperature 0.5)"]
    assert all(len(out["table"][r]) == 4 for r in rows)  # the four test splits
    assert out["table"]["oracle"]["SH/HS"]["SR"] == 100.0
    root = tmp_path / "qs"
    for path in (
        "evaluation/table.md",
        "evaluation/table.csv",
        "evaluation/table.tex",
        "learning_curves.png",
        "evaluation/success_by_distance.png",
        "kg/kg_paper.csv",
        "pretrain_audio/best.pt",
        "pretrain_vision/best.pt",
    ):
        assert (root / path).exists(), path
    for variant in ("savi", "ksaven"):
        for stage, frames in ((0, 96), (1, 48), (2, 24)):
            state = load_checkpoint(root / variant / f"stage{stage}" / "last.pt", "ppo")
            assert (state["variant"], state["stage"], state["frames"]) == (variant, stage, frames)
    results = read_evaluation(root / "evaluation")
    assert sorted(results) == ["ksaven-stage2-t0.5", "oracle", "random", "savi-stage2-t0.5"]
    assert all(len(results[a]["UH/US"]) == 3 and len(results[a]["SH/HS"]) == 4 for a in results)
    printed = capsys.readouterr().out
    assert "6 houses" in printed and "4 episodes of SH/HS and 3 of each other test split" in printed
    assert "96 + 48 + 24 frames (stage 0, the oracle imitated + stage 1 of PPO + stage 2 of PPO)" in printed
    assert "side by side in 2 processes:" in printed  # the default workers: the two agents trained at once

    stamps = {p: p.stat().st_mtime_ns for p in root.rglob("*.pt")}
    again = run_quickstart(config, progress=False)
    assert {p: p.stat().st_mtime_ns for p in root.rglob("*.pt")} == stamps  # nothing retrained
    assert capsys.readouterr().out.count("already trained") == 8  # 2 classifiers, 2 variants x 3 stages
    assert again["table"] == out["table"]  # the evaluation is read back from its JSONL


def test_step_configs_carry_the_scale_into_each_recipe(tmp_path):
    configs = step_configs(QuickstartConfig(out_dir=str(tmp_path), **TINY, memory_size=3))
    assert configs["pretrain_audio"].data.train == 48 and configs["pretrain_audio"].data.num_houses == 6
    assert configs["pretrain_vision"].data.num_houses == 6 and configs["pretrain_vision"].train.epochs == 1
    stage2 = configs["ksaven", 2]
    assert stage2.stage1_checkpoint == str(tmp_path / "ksaven" / "stage1" / "last.pt")
    assert (stage2.ppo.total_frames, stage2.ppo.frames_per_batch, stage2.num_houses) == (24, 24, 6)
    assert stage2.memory_size == 3
    stage0 = configs["ksaven", 0]
    assert (stage0.imitation.total_frames, stage0.imitation.frames_per_batch, stage0.num_houses) == (96, 24, 6)
    assert configs["ksaven", 1].init_checkpoint == str(tmp_path / "ksaven" / "stage0" / "last.pt")
    plain = step_configs(QuickstartConfig(out_dir=str(tmp_path), **{**TINY, "stage0_frames": 0}))
    assert ("ksaven", 0) not in plain and plain["ksaven", 1].init_checkpoint == ""
    # the defaults: stage 0 alone (the PPO stages are options); stage 2 without stage 1 starts from stage 0
    defaults = step_configs(QuickstartConfig(out_dir=str(tmp_path)))
    assert ("savi", 0) in defaults and ("savi", 1) not in defaults and ("savi", 2) not in defaults
    from ksaven.train.imitation import ImitationConfig

    assert defaults["savi", 0].imitation.epochs == ImitationConfig().epochs  # stage 0's own, not a copy
    assert step_configs(QuickstartConfig(out_dir=str(tmp_path), stage0_epochs=8))["savi", 0].imitation.epochs == 8
    assert not defaults["ksaven", 0].imitation.teacher_faces_goal
    facing = step_configs(QuickstartConfig(out_dir=str(tmp_path), stage0_teacher_faces_goal=True))
    assert facing["ksaven", 0].imitation.teacher_faces_goal and facing["savi", 0].imitation.teacher_faces_goal
    no_stage1 = step_configs(QuickstartConfig(out_dir=str(tmp_path), **{**TINY, "stage1_frames": 0}))
    assert no_stage1["savi", 2].stage1_checkpoint == str(tmp_path / "savi" / "stage0" / "last.pt")
    with pytest.raises(ValueError, match="stage 2 starts from a stage 0 or a stage 1"):
        run_quickstart(QuickstartConfig(out_dir=str(tmp_path), stage0_frames=0, stage1_frames=0), progress=False)
    assert (
        stage2.audio_checkpoint == configs["ksaven", 1].audio_checkpoint == str(tmp_path / "pretrain_audio" / "best.pt")
    )


def test_an_unknown_variant_is_named(tmp_path):
    with pytest.raises(ValueError, match="'audiogoal' is not one the quickstart trains"):
        run_quickstart(QuickstartConfig(out_dir=str(tmp_path), variants=("audiogoal",)), progress=False)


def test_no_train_evaluates_the_reference_agents_only(tmp_path, capsys):
    from ksaven.evaluate.figures import read_evaluation

    code = cli.main(
        [
            "quickstart",
            "--no-train",
            "--num-houses",
            "6",
            "--num-episodes",
            "4",
            "--sh-hs-episodes",
            "5",
            "--quiet",
            "--out",
            str(tmp_path / "qs"),
        ]
    )
    assert code == 0
    results = read_evaluation(tmp_path / "qs" / "evaluation")
    assert {s: len(results["random"][s]) for s in results["random"]} == {"SH/HS": 5, "SH/US": 4, "UH/HS": 4, "UH/US": 4}
    table = (tmp_path / "qs" / "evaluation" / "table.md").read_text()
    assert "| random |" in table and "| oracle |" in table and "stage" not in table
    assert "random and oracle agents" in capsys.readouterr().out
