"""Stored files: checkpoints whose bytes were damaged are refused by name, writes are atomic, follow the umask
and clean up the temporaries killed writers leave."""

import os
import random
import time

import numpy as np
import pytest
import torch

from ksaven.checkpoints import CheckpointError, load_checkpoint, save_checkpoint
from ksaven.files import STALE_SECONDS, FileFormatError, atomic_write, read_json_gz, write_json_gz


def big_checkpoint(path):
    torch.manual_seed(0)
    return save_checkpoint(path, {"model": {"w": torch.randn(200_000)}, "frames": 8}, "ppo")


def test_damaged_bytes_anywhere_in_the_data_are_named(tmp_path):
    path = big_checkpoint(tmp_path / "last.pt")
    raw = path.read_bytes()
    rng = random.Random(0)
    for _ in range(5):
        damaged = bytearray(raw)
        start = rng.randrange(len(raw) // 10, len(raw) - 4096)  # inside the weights, as in a bad sector
        for i in range(start, start + 4096):
            damaged[i] ^= 0xFF
        (tmp_path / "bad.pt").write_bytes(bytes(damaged))
        with pytest.raises(CheckpointError, match="bad.pt is (corrupt|not a readable checkpoint)"):
            load_checkpoint(tmp_path / "bad.pt", "ppo")
    (tmp_path / "cut.pt").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(CheckpointError, match="cut.pt is not a readable checkpoint.*truncated"):
        load_checkpoint(tmp_path / "cut.pt", "ppo")
    assert load_checkpoint(path, "ppo")["frames"] == 8  # the intact file still loads


def test_files_follow_the_umask(tmp_path):
    previous = os.umask(0o022)
    try:
        for path in (big_checkpoint(tmp_path / "a.pt"), write_json_gz(tmp_path / "h.json.gz", {"a": 1})):
            assert path.stat().st_mode & 0o777 == 0o644
        os.umask(0o077)
        assert big_checkpoint(tmp_path / "b.pt").stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(previous)


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = write_json_gz(tmp_path / "h.json.gz", {"a": 1})

    def fail(f):
        f.write(b"half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(path, fail)
    assert read_json_gz(path) == {"a": 1} and not list(tmp_path.glob(".*.tmp"))


def test_stale_temporaries_are_removed_and_fresh_ones_kept(tmp_path):
    stale, fresh = tmp_path / ".last.pt.abc.tmp", tmp_path / ".last.pt.def.tmp"
    for tmp in (stale, fresh):
        tmp.write_bytes(b"partial")
    old = time.time() - STALE_SECONDS - 10
    os.utime(stale, (old, old))
    big_checkpoint(tmp_path / "last.pt")
    assert not stale.exists() and fresh.exists()  # a young one may belong to a live writer


def test_corrupt_view_labels_are_named(tmp_path):
    from ksaven.sensors.vision import HouseViews

    (tmp_path / "labels.npz").write_bytes(b"PK\x03\x04 not really a zip")
    views = HouseViews(
        rgb=np.zeros((1, 4, 3, 2, 2), np.uint8), depth=np.zeros((1, 4, 1, 2, 2), np.float16), directory=tmp_path
    )
    with pytest.raises(FileFormatError, match="labels.npz are corrupt.*rendered again"):
        views.labels()


def test_damaged_views_are_rendered_again(tmp_path):
    from ksaven.sensors.vision import ViewCache
    from ksaven.world.house import generate_house

    house = generate_house(11, "tiny", size_class="small")
    cache = ViewCache(tmp_path)
    views = cache.views(house)
    directory, good = views.directory, np.array(views.rgb)
    raw = bytearray((directory / "rgb.npy").read_bytes())
    raw[-5000:] = bytes(len(raw[-5000:]))  # the last pixels zeroed: the right size and header, other bytes
    (directory / "rgb.npy").write_bytes(bytes(raw))
    with pytest.warns(UserWarning, match="rgb.npy does not match the digest"):
        again = ViewCache(tmp_path).views(house)
    assert np.array_equal(np.array(again.rgb), good)


def test_a_damaged_audio_shard_is_named_and_made_again(tmp_path):
    from ksaven.pretrain.audio import AudioDataConfig, SpectrogramSet, generate_audio_data

    data = AudioDataConfig(num_houses=6, train=8, val=0, test=0, unheard=0, shard_size=4, workers=0)
    root = generate_audio_data(data, tmp_path / "data", progress=False)
    shard = root / "train" / "shard_00001"
    good = np.load(shard / "spectrograms.npy")
    with (shard / "spectrograms.npy").open("r+b") as f:
        f.seek(-100, 2)
        f.write(bytes(100))
    with pytest.raises(
        FileFormatError, match="shard_00001/spectrograms.npy does not match.*makes the damaged shard anew"
    ):
        SpectrogramSet(root, "train")
    with pytest.warns(UserWarning, match="making .*shard_00001 again"):
        generate_audio_data(data, root, progress=False)
    assert np.array_equal(np.load(shard / "spectrograms.npy"), good) and len(SpectrogramSet(root, "train")) == 8
