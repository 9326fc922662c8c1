"""Faults and bad input, end to end: each case runs `ksaven` (or the envs) as a user would, checks the outcome
(the exit code, a one-line message naming the setting or file, no traceback, files left as they were), and
prints a table of case and outcome. Exits 1 if any case fails.

    python benchmarks/fault_injection.py [--out ksaven_runs/fault_injection]

Training runs are tiny (SAVi, 6 houses, 2 envs, 16 frames an update, 20 updates) on untrained classifier
checkpoints the script writes, so the whole table takes a few minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

UPDATES, FRAMES = 20, 16


def classifiers(root: Path) -> tuple[Path, Path]:
    from ksaven.checkpoints import save_checkpoint
    from ksaven.modules.resnet import resnet18

    paths = []
    for kind, outputs, stem, output in (
        ("audio_classifier", 21, "small", "softmax"),
        ("vision_classifier", 45, "image", "sigmoid"),
    ):
        torch.manual_seed(0)
        net = resnet18(3, outputs, width=4, stem=stem)
        config = {"in_channels": 3, "num_outputs": outputs, "width": 4, "stem": stem, "output": output}
        if kind == "audio_classifier":
            config.update(mean=[8.9, 8.9, 0.001], std=[5.0, 5.0, 0.04])
        paths.append(save_checkpoint(root / f"{kind}.pt", {"model": net.state_dict(), "model_config": config}, kind))
    return paths[0], paths[1]


class Cases:
    def __init__(self, root: Path):
        self.root = root
        self.audio, self.vision = classifiers(root)
        self.rows: list[tuple[str, bool, str]] = []

    def base(self, out: Path, *extra: str) -> list[str]:
        return [
            "train",
            "stage1",
            f"out_dir={out}",
            f"audio_checkpoint={self.audio}",
            "variant=savi",
            "num_houses=6",
            "num_envs=2",
            "max_steps=10",
            "model.d_model=16",
            "model.heads=2",
            "model.location_width=4",
            f"ppo.frames_per_batch={FRAMES}",
            f"ppo.total_frames={FRAMES * UPDATES}",
            "ppo.eval_every=0",
            "ppo.checkpoint_every=3",
            "ppo.logger=csv",
            *extra,
            "--quiet",
        ]

    def ksaven(self, *args: str, wait: bool = True):
        command = [sys.executable, "-m", "ksaven.cli", *args]
        env = {**os.environ, "PYTHONWARNINGS": "ignore"}
        if not wait:
            return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        return subprocess.run(command, capture_output=True, text=True, env=env)

    def record(self, name: str, ok: bool, detail: str) -> None:
        lines = [line for line in detail.strip().splitlines() if not line.startswith("pybullet build time")]
        self.rows.append((name, ok, lines[-1][:140] if lines else ""))
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {self.rows[-1][2]}", flush=True)

    def refused(self, name: str, result, *needles: str, untouched: dict | None = None) -> None:
        err = result.stderr
        ok = result.returncode == 2 and "Traceback" not in err and all(n in err for n in needles)
        ok = ok and all(digest(p) == h for p, h in (untouched or {}).items())
        self.record(name, ok, err if err.strip() else f"exit {result.returncode}")


def digest(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None


def logs(directory: Path) -> dict[str, str]:
    root = directory / "logs"
    return {str(p.relative_to(root)): p.read_text() for p in sorted(root.rglob("*.csv")) if "time" not in p.parts}


def weights(directory: Path) -> dict:
    return torch.load(directory / "last.pt", weights_only=True)["model"]


def same_weights(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def run_cases(c: Cases) -> None:
    ref = c.root / "reference"
    result = c.ksaven(*c.base(ref))
    c.record(
        "an uninterrupted run (the reference)", result.returncode == 0, result.stderr + f"\nexit {result.returncode}"
    )
    if result.returncode != 0:
        raise SystemExit(f"the reference run failed:\n{result.stderr[-3000:]}")
    reference = weights(ref), logs(ref)
    hashes = {ref / "last.pt": digest(ref / "last.pt")}

    # kill -9 at a random update, then --resume: the same weights and logs, bit for bit
    rng = random.Random(0)
    for trial, stop_after in enumerate(rng.sample(range(2, UPDATES - 15 + 1), 2)):  # 15 or more updates to go
        run = c.root / f"killed{trial}"
        process = c.ksaven(*c.base(run), wait=False)
        entropy = run / "logs" / "scalars" / "train" / "entropy.csv"
        while process.poll() is None and not (entropy.exists() and len(entropy.read_text().splitlines()) >= stop_after):
            time.sleep(0.05)
        process.send_signal(signal.SIGKILL)
        process.wait()
        # before the first checkpoint there is nothing to resume: the message says to start again with --overwrite
        again = "--resume" if (run / "last.pt").exists() else "--overwrite"
        resumed = c.ksaven(*c.base(run, again))
        same = resumed.returncode == 0 and same_weights(weights(run), reference[0]) and logs(run) == reference[1]
        c.record(
            f"kill -9 after update {stop_after}, then {again}: weights and logs equal the reference's",
            same,
            resumed.stderr + ("\nbitwise equal, no duplicate rows" if same else f"\nexit {resumed.returncode}"),
        )

    # a kill during a checkpoint's write leaves a partial temporary; last.pt is whole and the next save removes it
    run = c.root / "killed0"
    partial = run / ".last.pt.x1y2z3.tmp"
    partial.write_bytes((run / "last.pt").read_bytes()[:1000])
    old = time.time() - 7200
    os.utime(partial, (old, old))
    resumed = c.ksaven(*c.base(run, f"ppo.total_frames={FRAMES * (UPDATES + 3)}", "--resume"))
    c.record(
        "a partial temporary from a kill during a save",
        resumed.returncode == 0 and not partial.exists(),
        resumed.stderr + "\nignored, then removed by the next save",
    )

    c.refused(
        "training into a folder that holds a run, without --resume",
        c.ksaven(*c.base(ref)),
        "already holds a run",
        "--resume",
        "--overwrite",
        untouched=hashes,
    )
    typo = c.root / "typo"
    result = c.ksaven(*c.base(typo, "--resume"))
    c.refused("--resume where there is no last.pt", result, "nothing to resume")
    c.record("  ... and no folder is created for it", not typo.exists(), "")
    c.refused(
        "--resume with another ppo.lr",
        c.ksaven(*c.base(ref, "ppo.lr=0.01", "--resume")),
        "ppo.lr=0.0005 (now 0.01)",
        untouched=hashes,
    )
    c.refused(
        "--resume with another model.d_model",
        c.ksaven(*c.base(ref, "model.d_model=32", "--resume")),
        "model.d_model=16 (now 32)",
        untouched=hashes,
    )

    damaged = c.root / "damaged"
    damaged.mkdir()
    raw = bytearray((ref / "last.pt").read_bytes())
    start = len(raw) // 2
    raw[start : start + 4096] = bytes(b ^ 0xFF for b in raw[start : start + 4096])
    (damaged / "last.pt").write_bytes(bytes(raw))
    c.refused(
        "4 KB of flipped bytes in last.pt, then --resume",
        c.ksaven(*c.base(damaged, "--resume")),
        "last.pt",
        untouched={damaged / "last.pt": digest(damaged / "last.pt")},
    )
    (damaged / "last.pt").write_bytes(bytes(raw[:5000]))
    c.refused("a truncated last.pt, then --resume", c.ksaven(*c.base(damaged, "--resume")), "not a readable checkpoint")

    for override, needle in (
        ("ppo.checkpoint_every=0", "must be at least 1"),
        ("ppo.minibatches=0", "must be at least 1"),
        ("ppo.frames_per_batch=0", "must be at least 1"),
        ("num_envs=0", "must be at least 1"),
        ("ppo.total_frames=-5", "must be at least 1"),
        ("ppo.lr=-0.001", "must be >= 0"),
        ("world_seed=-1", "must be >= 0"),
    ):
        c.refused(f"bad value {override}", c.ksaven(*c.base(c.root / "bad", override)), override.split("=")[0], needle)
    for name, text, needle in (
        ("a YAML list", "- 1\n- 2\n", "holds a list"),
        ("a YAML syntax error", "ppo: {lr: [\n", "not valid YAML"),
    ):
        path = c.root / f"{name.replace(' ', '_')}.yaml"
        path.write_text(text)
        c.refused(f"--config with {name}", c.ksaven(*c.base(c.root / "bad", "--config", str(path))), needle)
    (c.root / "a_file").write_text("")
    c.refused("out_dir under a file", c.ksaven(*c.base(c.root / "a_file" / "run")), "cannot be written")
    c.refused(
        "swapped audio and vision checkpoints",
        c.ksaven(*c.base(c.root / "bad", f"audio_checkpoint={c.vision}")),
        "swapped",
    )

    run = c.root / "terminated"
    process = c.ksaven(*c.base(run), wait=False)
    entropy = run / "logs" / "scalars" / "train" / "entropy.csv"
    while process.poll() is None and not (entropy.exists() and len(entropy.read_text().splitlines()) >= 3):
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate()
    c.record(
        "SIGTERM: a checkpoint, then exit 130 with the command that resumes",
        process.returncode == 130 and "--resume" in err and (run / "last.pt").exists(),
        err or "",
    )
    result = c.ksaven(*c.base(run, "--overwrite"))
    c.record("--overwrite replaces a run", result.returncode == 0, result.stderr + f"\nexit {result.returncode}")

    previous = os.umask(0o022)
    mode = (ref / "last.pt").stat().st_mode & 0o777
    os.umask(previous)
    c.record("checkpoints follow the umask (022: 0644)", mode == 0o644, oct(mode))

    env_cases(c)


def env_cases(c: Cases) -> None:
    import gymnasium

    import ksaven  # noqa: F401  (registers the gym id)
    from ksaven import keys
    from ksaven.envs import SemanticAudioVisualNavEnv
    from ksaven.world import World

    env = gymnasium.make("ksaven/SemanticAudioNav-v0", num_houses=6)
    env.reset(seed=0)
    for action in (1.5, "1", float("nan"), True):
        try:
            env.step(action)
            c.record(f"gym action {action!r}", False, "accepted")
        except ValueError as exc:
            c.record(f"gym action {action!r}", True, str(exc))
    nav = SemanticAudioVisualNavEnv(2, world=World(num_houses=6))
    td = nav.reset()
    for name, action in (("all-zero", torch.zeros(2, 4)), ("NaN", torch.full((2, 4), float("nan")))):
        out = td.clone()
        out._tensordict[keys.ACTION] = action
        try:
            nav.step(out)
            c.record(f"TorchRL env {name} one-hot action", False, "accepted")
        except ValueError as exc:
            c.record(f"TorchRL env {name} one-hot action", True, str(exc))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("ksaven_runs/fault_injection"))
    args = parser.parse_args()
    if args.out.exists() and any(args.out.iterdir()):
        raise SystemExit(f"{args.out} is not empty; give another --out")
    args.out.mkdir(parents=True, exist_ok=True)
    np.seterr(all="ignore")
    cases = Cases(args.out.resolve())
    start = time.time()
    run_cases(cases)
    passed = sum(ok for _, ok, _ in cases.rows)
    print("\n| case | outcome |\n|---|---|")
    for name, ok, detail in cases.rows:
        print(f"| {name} | {'handled' if ok else '**not handled**'}: {detail.replace('|', '/')} |")
    print(f"\n{passed} of {len(cases.rows)} cases handled ({time.time() - start:.0f} s)")
    sys.exit(0 if passed == len(cases.rows) else 1)


if __name__ == "__main__":
    main()
