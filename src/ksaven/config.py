"""Recipe configs: a dataclass per recipe, mirrored by a YAML file, overridden by ``key=value`` arguments.

Only recipes read configs; package factories take plain values. :func:`load_config` merges, in order, the
dataclass defaults, a YAML file and dotted command-line overrides (``train.epochs=2``), checking every key
and type against the dataclass (OmegaConf structured configs) and every ``logger`` field against
:data:`LOGGERS`, and returns the dataclass instance; :func:`config_dict` turns one back into plain data for
checkpoints, :func:`config_yaml` into the YAML that ``load_config`` reads back.

The recipes' YAML files ship in the package (``ksaven/configs/*.yaml``) and are named without their folder
and suffix: ``stage1`` is ``stage1.yaml``, and relative to its recipe ``paper`` is ``stage1_paper.yaml``
(:func:`shipped_configs`). A value with a ``/`` or a ``.yaml`` suffix is a path to a file of one's own.

Examples:
    >>> import dataclasses
    >>> @dataclasses.dataclass
    ... class Run:
    ...     epochs: int = 3
    ...     name: str = "a"
    >>> load_config(Run, overrides=["epochs=5"])
    Run(epochs=5, name='a')
    >>> load_config(Run, overrides=["epoch=5"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: bad config for Run: Key 'epoch' not in 'Run'...; valid keys: epochs, name
    >>> config_dict(Run())
    {'epochs': 3, 'name': 'a'}
    >>> print(config_yaml(Run()), end="")
    epochs: 3
    name: a
    >>> sorted(shipped_configs("stage1"))
    ['paper', 'stage1', 'stage1_paper']
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import inspect
import os
import sys
from importlib import resources
from pathlib import Path
from typing import TypeVar

import yaml
from omegaconf import OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

from ksaven.run_directory import claim_run_directory, follows_checkpoint, rerun_command

T = TypeVar("T")


#: The ``logger:`` values, each TorchRL's ``get_logger`` type, with the package it needs ("" and "none": no logger).
LOGGERS: dict[str, str | None] = {
    "csv": None,
    "tensorboard": "tensorboard",
    "wandb": "wandb",
    "mlflow": "mlflow",
    "": None,
    "none": None,
}


def check_logger(kind: str, field: str = "logger") -> None:
    """Refuse a logger name TorchRL's ``get_logger`` does not know, or one whose package is not installed."""
    if kind not in LOGGERS:
        raise ValueError(
            f"{field}={kind!r} is not a logger; choose one of {', '.join(map(repr, LOGGERS))} "
            f"('' and 'none': no logger)"
        )
    package = LOGGERS[kind]
    if package is not None and importlib.util.find_spec(package) is None:
        raise ValueError(f"{field}={kind!r} needs the {package} package: pip install {package} (or {field}=csv)")


def _check_loggers(config, prefix: str = "") -> None:
    """:func:`check_logger` on every field named ``logger`` of a dataclass config, nested ones included."""
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if dataclasses.is_dataclass(value):
            _check_loggers(value, f"{prefix}{field.name}.")
        elif field.name == "logger":
            check_logger(value, prefix + field.name)


#: The domain of every numeric setting the configs have, by field name (wherever it is nested).
_POSITIVE_COUNTS = {
    "audio_epochs",
    "audio_spectrograms",
    "audio_width",
    "batch_size",
    "channels",
    "checkpoint_every",
    "d_model",
    "decoder_layers",
    "encoder_layers",
    "epochs",
    "eval_envs",
    "frames_per_batch",
    "heads",
    "hidden",
    "location_width",
    "max_steps",
    "minibatches",
    "num_envs",
    "num_episodes",
    "num_houses",
    "shard_size",
    "total_frames",
    "vision_epochs",
    "vision_width",
    "width",
    "collector_workers",
    "patience",
    "classifier_patience",
    "memory_size",
}
_NON_NEGATIVE = {
    "eval_every",
    "eval_episodes",
    "num_workers",
    "workers",
    "audio_workers",
    "shift",
    "train",
    "val",
    "test",
    "unheard",
    "stage0_frames",
    "stage1_frames",
    "stage2_frames",
    "weight_decay",
    "entropy_coef",
    "value_coef",
    "location_coef",
    "drr_coef",
    "jitter",
    "lr",
    "location_lr",  # a learning rate of 0 freezes, for checks
}
_POSITIVE_REALS = {"eps", "max_grad_norm", "location_max_grad_norm", "clip_epsilon"}
_FRACTIONS = {"gamma", "lmbda", "val_share", "threshold"}


def domain_error(name: str, value) -> str | None:
    """Why ``value`` is not allowed for a setting called ``name`` (None if it is, or if ``name`` has no domain).

    Examples:
        >>> domain_error("lr", -0.001)
        'must be >= 0'
        >>> domain_error("world_seed", 3) is None
        True
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if name in _POSITIVE_COUNTS and value < 1:
        return "must be at least 1"
    if (name in _NON_NEGATIVE or name.endswith("seed")) and value < 0:
        return "must be >= 0"
    if name in _POSITIVE_REALS and not value > 0:
        return "must be > 0"
    if name in _FRACTIONS and not 0 <= value <= 1:
        return "must lie in [0, 1]"
    if isinstance(value, float) and value != value:
        return "must be a number, not NaN"
    return None


def _check_domains(config, prefix: str = "") -> None:
    """:func:`domain_error` on every field of a dataclass config; the first bad one is raised, named in full."""
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if dataclasses.is_dataclass(value):
            _check_domains(value, f"{prefix}{field.name}.")
        elif (why := domain_error(field.name, value)) is not None:
            raise ValueError(f"{prefix}{field.name}={value} {why}")


def shipped_configs(recipe: str | None = None) -> dict[str, Path]:
    """The YAML files shipped in ``ksaven/configs``, by name: each by its stem (``stage1_paper``); with a
    ``recipe``, only that recipe's files, its variants also by their suffix (``paper`` for ``stage1_paper``)."""
    root = Path(resources.files("ksaven").joinpath("configs"))
    files = {file.stem: file for file in sorted(root.glob("*.yaml"))}
    if recipe is None:
        return files
    own = {stem: file for stem, file in files.items() if stem == recipe or stem.startswith(recipe + "_")}
    return {**own, **{stem.removeprefix(recipe + "_"): file for stem, file in own.items() if stem != recipe}}


def config_names(recipe: str | None = None) -> list[str]:
    """The shortest name of each shipped config (of ``recipe``'s: itself, then its variants' suffixes)."""
    if recipe is None:
        return list(shipped_configs())
    return [name for name in shipped_configs(recipe) if name == recipe or not name.startswith(recipe + "_")]


def _is_path(config: str | os.PathLike) -> bool:
    text = os.fspath(config)
    return isinstance(config, os.PathLike) or "/" in text or os.sep in text or text.endswith((".yaml", ".yml"))


def resolve_config(config: str | os.PathLike | None, recipe: str | None = None) -> Path | None:
    """The file a ``--config`` value means: a path (with a ``/`` or a ``.yaml`` suffix) as given, or a shipped
    config by name (see :func:`shipped_configs`; with ``recipe``, its variants by their suffix)."""
    if config is None or _is_path(config):
        return None if config is None else Path(config)
    names = shipped_configs(recipe)
    if config not in names:
        owner = f" for {recipe}" if recipe else ""
        raise ValueError(
            f"unknown config {config!r}{owner}; the shipped ones are {', '.join(config_names(recipe))}; "
            f"or give the path of a YAML file (with a / or ending in .yaml)"
        )
    return names[config]


def load_config(
    schema: type[T], path: str | os.PathLike | None = None, overrides=(), *, recipe: str | None = None
) -> T:
    """``schema`` (a dataclass) filled from its defaults, then ``path`` (a YAML file, or a shipped config's name:
    see :func:`resolve_config`, which ``recipe`` is passed to), then ``overrides``."""
    path = resolve_config(path, recipe)
    try:
        config = OmegaConf.structured(schema)
        if path is not None:
            if not path.exists():
                raise FileNotFoundError(f"config file {path} does not exist")
            config = OmegaConf.merge(config, _read_yaml(path))
        if overrides:
            config = OmegaConf.merge(config, OmegaConf.from_dotlist(list(overrides)))
        loaded = OmegaConf.to_object(config)
    except OmegaConfBaseException as exc:
        message = f"bad config for {schema.__name__}: {exc}".replace("\n", "; ")
        if isinstance(exc, ConfigKeyError):  # name what the key could have been
            message += f"; valid keys: {', '.join(_keys(schema))}"
        raise ValueError(message) from exc
    try:
        _check_loggers(loaded)
        _check_domains(loaded)
    except ValueError as exc:
        raise ValueError(f"bad config for {schema.__name__}: {exc}") from None
    return loaded


def _read_yaml(path: Path):
    """A config file as OmegaConf reads it; a syntax error or a file that is not a mapping is named with the fix."""
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark is not None else str(path)
        raise ValueError(
            f"config file {where} is not valid YAML ({getattr(exc, 'problem', None) or exc}); fix it "
            f"or pass another --config"
        ) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ValueError(
            f"config file {path} holds a {type(data).__name__}; a config is a mapping of keys to values "
            f"(key: value lines), as --print-config writes"
        )
    return OmegaConf.create(data)


def _keys(schema, prefix: str = "") -> list[str]:
    """The dotted keys of a dataclass config, nested dataclasses expanded."""
    out = []
    for field in dataclasses.fields(schema):
        default = field.default_factory() if field.default_factory is not dataclasses.MISSING else field.default
        if dataclasses.is_dataclass(default):
            out += _keys(type(default), f"{prefix}{field.name}.")
        else:
            out.append(prefix + field.name)
    return out


def config_dict(config) -> dict:
    """A dataclass config as plain nested data (for checkpoints and logs)."""
    return dataclasses.asdict(config)


def config_yaml(config) -> str:
    """A dataclass config as the YAML that :func:`load_config` reads back to the same config."""
    return OmegaConf.to_yaml(OmegaConf.structured(config))


def dump_config(config, path: str | os.PathLike) -> Path:
    """Write a config as YAML (what a checkpoint's run used, for reading, and for ``--config``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(config_yaml(config))
    return path


def add_recipe_arguments(parser, default_config: str | os.PathLike | None = None) -> None:
    """The options every recipe (and its ``ksaven`` sub-command) takes:
    ``[key=value ...] [--config NAME|FILE] [--resume | --overwrite] [--quiet] [--print-config] [--num-houses N]
    [--world-seed S]``.

    ``default_config`` is the recipe's shipped config by name (``"stage1"``); the recipe's other shipped
    configs are then named by their suffix (``--config paper``). It is kept as ``args.recipe``."""
    recipe = None if default_config is None or _is_path(default_config) else str(default_config)
    names = ", ".join(config_names(recipe)) if recipe else "see ksaven/configs"
    parser.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides, e.g. train.epochs=2")
    parser.add_argument(
        "--config",
        default=None if default_config is None else str(default_config),
        metavar="NAME|FILE",
        help=f"a shipped config by name ({names}) or a "
        f"YAML file (default: {default_config or 'the dataclass defaults, the small config'})",
    )
    parser.add_argument("--resume", action="store_true", help="continue the run in out_dir from its last.pt")
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run out_dir holds (without it, a folder that holds a run is refused)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument(
        "--print-config",
        action="store_true",
        help="print the resolved config as YAML (which --config reads back) and exit",
    )
    parser.add_argument(
        "--num-houses",
        type=int,
        default=None,
        help="houses in the world (sets the config's num_houses wherever it is, e.g. data.num_houses)",
    )
    parser.add_argument("--world-seed", type=int, default=None, help="the world's seed (sets world_seed likewise)")
    parser.set_defaults(recipe=recipe)


WORLD_FIELDS = ("num_houses", "world_seed")


def world_overrides(schema, args) -> list[str]:
    """``key=value`` overrides for ``--num-houses`` / ``--world-seed``: the world is spelled ``num_houses`` and
    ``world_seed`` in every config, at the top of the training configs and under ``data`` in pretraining.

    Examples:
        >>> import argparse, dataclasses
        >>> @dataclasses.dataclass
        ... class Data:
        ...     num_houses: int = 85
        >>> @dataclasses.dataclass
        ... class Recipe:
        ...     data: Data = dataclasses.field(default_factory=Data)
        >>> world_overrides(Recipe, argparse.Namespace(num_houses=12, world_seed=None))
        ['data.num_houses=12']
    """
    out = []
    for name in WORLD_FIELDS:
        value = getattr(args, name, None)
        if value is None:
            continue
        found = [key for key in _keys(schema) if key.rsplit(".", 1)[-1] == name]
        if not found:
            raise ValueError(f"--{name.replace('_', '-')}: {schema.__name__} has no {name} (it builds no world)")
        out += [f"{key}={value}" for key in found]
    return out


def check_overrides(overrides) -> None:
    """Refuse a command-line override that is not ``key=value``."""
    bad = [o for o in overrides if "=" not in o]
    if bad:
        raise ValueError(f"overrides must look like key=value (for example train.epochs=2), got {bad}")


def recipe_parser(description: str, default_config: str | os.PathLike | None = None):
    """The command line every recipe shares (see :func:`add_recipe_arguments`)."""
    parser = argparse.ArgumentParser(description=description)
    add_recipe_arguments(parser, default_config)
    return parser


def parse_recipe(schema: type[T], argv=None, *, description: str = "", default_config=None):
    """``(config, args)`` of a recipe command line (see :func:`recipe_parser`); bad overrides are errors."""
    parser = recipe_parser(description, default_config)
    args = parser.parse_args(argv)
    try:
        check_overrides(args.overrides)
        overrides = [*world_overrides(schema, args), *args.overrides]  # key=value wins over the flags
        return load_config(schema, args.config, overrides, recipe=args.recipe), args
    except (ValueError, FileNotFoundError) as exc:  # a bad key, type or file: the message, no traceback
        parser.error(str(exc))


def write_run_config(config) -> Path | None:
    """``<out_dir>/config.yaml`` of a training run, from the main process of a ``torchrun`` (None elsewhere).
    The stages call it after their own checks, so a refused run leaves no folder behind."""
    if os.environ.get("RANK", "0") != "0":
        return None
    return dump_config(config, Path(config.out_dir) / "config.yaml")


def start_run(config, resume: bool | str = False, overwrite: bool = False) -> bool:
    """Claim ``config.out_dir`` (:func:`ksaven.run_directory.claim_run_directory`) and write its ``config.yaml``;
    returns whether to resume. In a ``torchrun``, only the main process checks and writes; the others follow the
    checkpoint."""
    if os.environ.get("RANK", "0") != "0":
        return follows_checkpoint(config.out_dir, resume)
    resuming = claim_run_directory(config.out_dir, resume, overwrite)
    write_run_config(config)
    return resuming


def run_recipe(run, config, args, show=None) -> int:
    """Print the config as YAML (``--print-config``) or ``run(config, resume=..., progress=...)`` and ``show`` its
    result."""
    if args.print_config:
        print(config_yaml(config), end="")
        return 0

    kwargs = dict(resume=args.resume, progress=not args.quiet)
    if getattr(args, "overwrite", False):
        if "overwrite" not in inspect.signature(run).parameters:
            raise ValueError("--overwrite: this recipe reuses what is finished and never overwrites a run")
        kwargs["overwrite"] = True
    try:
        result = run(config, **kwargs)
    except KeyboardInterrupt:
        print(
            f"interrupted; `{rerun_command('--resume', drop=('--overwrite',))}` continues from the last checkpoint",
            file=sys.stderr,
        )
        return 130
    if show is not None:
        show(result)
    if isinstance(result, dict) and result.get("interrupted"):
        print(
            f"stopped by {result['interrupted']}; `{rerun_command('--resume', drop=('--overwrite',))}` continues it",
            file=sys.stderr,
        )
        return 130  # so `stage1 && stage2` does not go on with a partial stage 1
    return 0


def recipe_main(schema: type[T], run, *, description: str, default_config=None, argv=None, show=None) -> int:
    """A whole recipe script: parse its command line, run it (see :func:`run_recipe`), and turn a bad value or a
    missing file into ``error: ...`` and exit status 2 (no traceback)."""
    config, args = parse_recipe(schema, argv, description=description, default_config=default_config)
    try:
        return run_recipe(run, config, args, show)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
