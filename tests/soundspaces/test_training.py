"""Training recipes take ``data=soundspaces:ROOT``: a tiny stage-1 run on the fixture root trains and checkpoints."""

import pytest

from ksaven.config import load_config
from ksaven.soundspaces import SoundSpacesWorld
from ksaven.soundspaces.world import make_world
from ksaven.train.stage1 import Stage1Config, run_stage1
from ksaven.world import World


def test_make_world_reads_the_data_option(ss_root):
    assert isinstance(make_world("", 0, 6), World) and isinstance(
        make_world(f"soundspaces:{ss_root}"), SoundSpacesWorld
    )
    with pytest.raises(ValueError, match="is not a SoundSpaces root"):
        make_world("habitat:/x")


def test_a_tiny_stage1_run_on_a_root(tmp_path, fake_checkpoints, ss_root):
    audio, vision = fake_checkpoints
    overrides = [
        f"out_dir={tmp_path}/run",
        f"audio_checkpoint={audio}",
        f"vision_checkpoint={vision}",
        f"data=soundspaces:{ss_root}",
        "num_envs=2",
        "max_steps=8",
        "model.d_model=16",
        "model.location_width=4",
        "ppo.total_frames=16",
        "ppo.frames_per_batch=16",
        "ppo.curriculum=[]",
        "ppo.eval_every=1",
        "ppo.eval_episodes=2",
        "ppo.logger=''",
    ]
    summary = run_stage1(load_config(Stage1Config, "stage1", overrides), progress=False)
    assert summary["frames"] == 16 and (tmp_path / "run" / "last.pt").exists()
