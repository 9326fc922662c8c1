"""A training run's folder: never overwritten by accident, resumed only from a checkpoint that is there, and
its CSV logs continued without the rows a kill made stale.

Every trainer (``ksaven.train.ppo``, ``ksaven.train.imitation``, ``ksaven.pretrain.loop``) and every stage's
``run_stage*`` calls :func:`claim_run_directory` before it writes anything:

=========================  =====================================  ==========================================
``resume``                 the folder holds a run                 it does not
=========================  =====================================  ==========================================
``False`` (the default)    refused (``overwrite=True`` replaces)  a new run
``True`` (``--resume``)    continued from its ``last.pt``         refused: nothing to resume
``"auto"`` (quickstart,    continued                              a new run
experiments)
=========================  =====================================  ==========================================

A folder "holds a run" when it has a ``last.pt`` or non-empty ``logs/``.
"""

from __future__ import annotations

import os
import shlex
import shutil
import sys
from pathlib import Path

from ksaven.files import atomic_write

#: What a trainer writes into its folder; ``overwrite=True`` removes these and nothing else.
RUN_FILES = ("last.pt", "best.pt", "logs", "config.yaml", "report.json", "report.md")


class RunDirectoryError(ValueError):
    """A run folder that holds a run it was not asked to continue, or no run it was asked to continue."""


def rerun_command(*add: str, drop: tuple[str, ...] = ()) -> str:
    """This process's command line with ``add`` appended and ``drop`` removed, quoted for a shell (for the
    messages that tell a user what to type)."""
    argv = [a for a in sys.argv if a not in drop]
    program = Path(argv[0])
    argv[0] = (
        "ksaven" if program.name == "ksaven" or program.parts[-2:] == ("ksaven", "cli.py") else f"python {argv[0]}"
    )
    return " ".join([argv[0], *map(shlex.quote, argv[1:]), *[a for a in add if a not in argv]])


def holds_run(directory: str | os.PathLike) -> bool:
    directory = Path(directory)
    logs = directory / "logs"
    return (directory / "last.pt").exists() or (logs.is_dir() and any(logs.rglob("*.csv")))


def claim_run_directory(directory: str | os.PathLike, resume: bool | str = False, overwrite: bool = False) -> bool:
    """Check ``directory`` against ``resume`` (see the module docstring) and return whether to resume from its
    ``last.pt``. ``overwrite=True`` first removes a previous run's files (:data:`RUN_FILES`)."""
    if resume not in (True, False, "auto"):
        raise ValueError(f"resume={resume!r}; expected True, False or 'auto'")
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise RunDirectoryError(f"out_dir={directory} is a file, not a folder; choose another out_dir")
    checkpoint = directory / "last.pt"
    if overwrite:
        if resume is True:
            raise RunDirectoryError("--resume and --overwrite contradict each other; pass one of them")
        for name in RUN_FILES:
            path = directory / name
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
        return False
    if resume is True:
        if not checkpoint.exists() and holds_run(directory):
            raise RunDirectoryError(
                f"--resume: {directory} has logs but no last.pt (the run stopped before its first "
                f"checkpoint); start it again with `{rerun_command('--overwrite', drop=('--resume',))}`"
            )
        if not checkpoint.exists():
            raise RunDirectoryError(
                f"--resume: {checkpoint} does not exist, so there is nothing to resume; check "
                f"out_dir, or start a new run there without --resume: {rerun_command(drop=('--resume',))}"
            )
        check_writable(directory)
        return True
    if resume == "auto":
        resuming = checkpoint.exists()
        check_writable(directory)
        return resuming
    if holds_run(directory):
        raise RunDirectoryError(
            f"out_dir={directory} already holds a run ({'last.pt' if checkpoint.exists() else 'logs'}); "
            f"continue it with `{rerun_command('--resume')}`, give another out_dir=... for a new "
            f"run, or pass --overwrite to replace it"
        )
    check_writable(directory)
    return False


def follows_checkpoint(directory: str | os.PathLike, resume: bool | str) -> bool:
    """Whether a process that does not claim the folder (a ``torchrun`` rank other than 0) resumes: the main
    process has checked ``directory`` with :func:`claim_run_directory`, so only the checkpoint's presence counts."""
    return bool(resume) and (Path(directory) / "last.pt").exists()


#: The free space a run folder needs before training starts (a small config's checkpoint is a few MB).
MIN_FREE_BYTES = 64 * 2**20


def check_writable(directory: Path) -> None:
    """Create ``directory`` and check a file can be written there and the disk has :data:`MIN_FREE_BYTES` free,
    before any work starts; each failure is named with the folder."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = directory / f".write-test.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise RunDirectoryError(
            f"out_dir={directory} cannot be written ({exc.strerror or exc}); choose another out_dir="
        ) from exc
    free = shutil.disk_usage(directory).free
    if free < MIN_FREE_BYTES:
        raise RunDirectoryError(
            f"out_dir={directory} has {free / 2**20:.0f} MiB free; a run needs at least "
            f"{MIN_FREE_BYTES // 2**20} MiB for its checkpoints: free space or choose another out_dir="
        )


def trim_logs(directory: str | os.PathLike, last_step: float) -> int:
    """Drop the rows of every ``step,value`` CSV log under ``directory`` logged after ``last_step`` (what a run
    logged between its last checkpoint and a kill, which the resumed run logs again); returns the rows dropped."""
    dropped = 0
    for path in Path(directory).rglob("*.csv"):
        lines = path.read_text().splitlines(keepends=True)
        kept = [line for line in lines if not _after(line, last_step)]
        if len(kept) != len(lines):
            dropped += len(lines) - len(kept)
            text = "".join(kept).encode()
            atomic_write(path, lambda f, text=text: f.write(text))
    return dropped


def _after(line: str, last_step: float) -> bool:
    try:
        return float(line.split(",", 1)[0]) > last_step
    except ValueError:  # a header or a line that is not step,value
        return False


#: Settings a resumed run may change: how long it runs, how often it checkpoints, evaluates and logs, where its
#: processes run; anything else would make the checkpoint's config a false record of what trained it.
RESUMABLE_CHANGES = (
    "out_dir",
    "total_frames",
    "epochs",
    "patience",
    "checkpoint_every",
    "eval_every",
    "eval_episodes",
    "logger",
    "device",
    "collector_workers",
    "num_workers",
    "threads",
)

#: Settings added after runs were made, each with the value that trains as those runs did: a checkpoint whose
#: config lacks one resumes under that value, and is refused under another.
ADDED_SETTINGS = {
    "gen_init": "torch",
    "value_detached": False,
    "overrule_stop": False,
    "temperature": 1.0,
    "teacher_faces_goal": False,
    "labels": "plan",
}


def _flatten(config, prefix: str = "") -> dict:
    out = {}
    for key, value in (config or {}).items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def check_resumed_config(saved: dict, current: dict, checkpoint: str | os.PathLike) -> None:
    """Refuse to resume ``checkpoint`` (whose run had config ``saved``) under a ``current`` config that differs in
    any setting but :data:`RESUMABLE_CHANGES`, naming each differing key with both values.

    Examples:
        >>> check_resumed_config({"ppo": {"lr": 1e-3, "total_frames": 8}}, {"ppo": {"lr": 1e-3, "total_frames": 16}}, "last.pt")
        >>> check_resumed_config({"ppo": {"lr": 1e-3}}, {"ppo": {"lr": 5e-4}}, "last.pt")
        Traceback (most recent call last):
        ...
        ksaven.run_directory.RunDirectoryError: last.pt was trained with other settings: ppo.lr=0.001 (now 0.0005); resume with the run's config (its config.yaml), or start a new run in another out_dir
        >>> check_resumed_config({"model": {"d_model": 64}}, {"model": {"d_model": 64, "gen_init": "torch"}}, "last.pt")
    """
    if not saved or not current:
        return
    old, new = _flatten(saved), _flatten(current)
    for key in set(new) - set(old):
        if key.rsplit(".", 1)[-1] in ADDED_SETTINGS:
            old[key] = ADDED_SETTINGS[key.rsplit(".", 1)[-1]]
    differing = [
        key
        for key in sorted(set(old) | set(new))
        if old.get(key) != new.get(key) and key.rsplit(".", 1)[-1] not in RESUMABLE_CHANGES
    ]
    if differing:
        changes = ", ".join(f"{key}={old.get(key)!r} (now {new.get(key)!r})".replace("'", "") for key in differing)
        raise RunDirectoryError(
            f"{checkpoint} was trained with other settings: {changes}; resume with the run's "
            f"config (its config.yaml), or start a new run in another out_dir"
        )
